// The jobs: a table of one page of jobs (newest first), filtered by status, refreshed every 2 s.

import { api } from "../api.js";
import { fill, h, table } from "../dom.js";
import { num, when } from "../format.js";
import { marks } from "../goals.js";
import { every, explain, say } from "../ui.js";

export const STATUSES = ["queued", "running", "succeeded", "failed", "cancelled"];
const PAGE = 25; // jobs per page unless the URL says (`#/jobs?limit=50`); the service allows up to 500

export function statusBadge(status) {
  return h("span", { class: `status status-${status}` }, status);
}

/** A job's state and its marks (goals.js): "succeeded · infeasible · saturated", each mark a badge of its own. */
export function statusBadges(job) {
  return h("span", { class: "statuses" }, statusBadge(job.status), marks(job).map((mark) => [" · ", h("span", { class: `mark mark-${mark.replace(/ /g, "-")}` }, mark)]));
}

function progressCell(job) {
  const { generation, generations } = job.progress;
  return h("span", { class: "progress" }, h("progress", { max: generations, value: generation }), ` ${generation}/${generations}`);
}

function row(job, selected, onToggle) {
  const s = job.spec;
  const custom = Object.keys(s.scenario.robot || {}).length > 0;
  const objective = `${s.objective?.kind ?? "eq12"}${s.algorithm ? ` · ${s.algorithm.name}` : ""}`;
  return h(
    "tr",
    { "data-job": job.id },
    h("td", {}, h("input", { type: "checkbox", checked: selected.has(job.id), "aria-label": `select job ${job.id}`, onchange: (e) => onToggle(job.id, e.target.checked) })),
    h("td", {}, h("a", { href: `#/jobs/${job.id}` }, `#${job.id}`)),
    h("td", {}, statusBadges(job)),
    h("td", {}, s.controller),
    h("td", {}, s.controller === "fic" ? s.scenario.fic_form : "—"),
    h("td", {}, s.scenario.trajectory),
    h("td", {}, objective),
    h("td", {}, custom ? h("span", { class: "tag" }, "custom") : "default"),
    h("td", {}, progressCell(job)),
    h("td", { class: "num" }, num(job.result?.cost ?? job.progress.best_cost)),
    h("td", {}, when(job.created_at)),
  );
}

export function jobsView(el, params) {
  const status = params.get("status") || "";
  const offset = Math.max(0, Number(params.get("offset")) || 0);
  const limit = Math.min(500, Math.max(1, Number(params.get("limit")) || PAGE));
  const selected = new Set();
  const go = (next) => {
    const q = new URLSearchParams();
    if (next.status) q.set("status", next.status);
    if (next.offset) q.set("offset", String(next.offset));
    if (limit !== PAGE) q.set("limit", String(limit));
    location.hash = `#/jobs${q.toString() ? `?${q}` : ""}`;
  };
  const filter = h(
    "select",
    { id: "status-filter", "aria-label": "status", onchange: (e) => go({ status: e.target.value, offset: 0 }) },
    h("option", { value: "" }, "all statuses"),
    STATUSES.map((s) => h("option", { value: s, selected: s === status }, s)),
  );
  const compare = h("button", { type: "button", id: "compare-selected", disabled: true, onclick: () => (location.hash = `#/compare?ids=${[...selected].join(",")}`) }, "Compare selected");
  const onToggle = (id, on) => {
    if (on) selected.add(id);
    else selected.delete(id);
    compare.disabled = selected.size < 1;
  };
  const body = h("div", { id: "jobs-table" }, h("p", { class: "muted" }, "Loading…"));
  const pager = h("div", { class: "pager" });
  fill(el, h("div", { class: "toolbar" }, h("h1", {}, "Jobs"), filter, compare, h("a", { class: "button", href: "#/submit" }, "Submit a job")), body, pager);

  const head = ["", "id", "status", "controller", "FIC form", "path", "objective", "robot", "progress", "best J", "created"];
  const refresh = async () => {
    const q = new URLSearchParams({ limit: String(limit), offset: String(offset) });
    if (status) q.set("status", status);
    let page;
    try {
      page = await api(`/jobs?${q}`);
    } catch (error) {
      if (error.status !== 401) say(`Could not list the jobs: ${explain(error)}`);
      return;
    }
    say(null);
    const rows = page.data.map((job) => row(job, selected, onToggle));
    fill(body, page.data.length ? table(head, rows, { class: "jobs" }) : h("p", { class: "muted" }, status ? `No ${status} job.` : "No job yet."));
    const last = Math.min(offset + page.data.length, page.count);
    fill(
      pager,
      h("button", { type: "button", id: "page-prev", disabled: offset === 0, onclick: () => go({ status, offset: Math.max(0, offset - limit) }) }, "← Newer"),
      h("span", { id: "page-range" }, page.count ? ` ${offset + 1}–${last} of ${page.count} ` : " 0 of 0 "),
      h("button", { type: "button", id: "page-next", disabled: last >= page.count, onclick: () => go({ status, offset: offset + limit }) }, "Older →"),
    );
  };
  return every(2, refresh);
}
