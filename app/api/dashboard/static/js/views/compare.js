// Compare: the convergence of several jobs overlaid (best J per generation) and their results side by side.

import { api } from "../api.js";
import { fill, h, table } from "../dom.js";
import { num, percent } from "../format.js";
import { lineChart } from "../charts.js";
import { explain } from "../ui.js";
import { statusBadge } from "./jobs.js";

function parseIds(text) {
  return [...new Set((text.match(/\d+/g) || []).map(Number).filter((n) => n > 0))];
}

const ROWS = [
  ["status", (j) => statusBadge(j.status)],
  ["controller", (j) => j.spec.controller + (j.spec.controller === "fic" ? ` (${j.spec.scenario.fic_form})` : "")],
  ["path", (j) => j.spec.scenario.trajectory],
  ["objective", (j) => `${j.spec.objective?.kind ?? "eq12"} · ${j.spec.algorithm?.name ?? "ga"}`],
  ["robot", (j) => (Object.keys(j.spec.scenario.robot || {}).length ? "custom" : "default")],
  ["population × generations", (j) => `${j.spec.ga.population} × ${j.spec.ga.generations}`],
  ["seed", (j) => String(j.spec.ga.seed)],
  ["best J", (j) => num(j.result?.cost ?? j.progress.best_cost)],
  ["e_MS [deg²]", (j) => num(j.result?.e_ms)],
  ["effort E", (j) => num(j.result?.effort)],
  ["saturation", (j) => percent(j.result?.saturation)],
  ["peak torque [N·m]", (j) => (j.result ? num(Math.max(...j.result.torque_peak)) : "—")],
  ["validation mean J", (j) => num(j.result?.validation?.mean)],
  ["feasible", (j) => (j.result?.feasible === undefined ? "—" : j.result.feasible ? "yes" : "no")],
  ["compute time [s]", (j) => num(j.history.at(-1)?.elapsed_s, 3)],
];

export function compareView(el, params) {
  const ids = parseIds(params.get("ids") || "");
  const input = h("input", { type: "text", id: "compare-ids", value: ids.join(", "), placeholder: "job ids, e.g. 3, 4, 7", "aria-label": "job ids" });
  const form = h(
    "form",
    { class: "toolbar", onsubmit: (e) => (e.preventDefault(), (location.hash = `#/compare?ids=${parseIds(input.value).join(",")}`)) },
    h("h1", {}, "Compare jobs"),
    input,
    h("button", { type: "submit" }, "Compare"),
  );
  const chartEl = h("div", { class: "chart", id: "compare-chart" });
  const tableEl = h("div", { id: "compare-table" });
  fill(el, form, chartEl, tableEl);
  if (!ids.length) {
    fill(tableEl, h("p", { class: "muted" }, "Name the jobs to compare, or select them in the jobs table."));
    return null;
  }
  const abort = new AbortController();
  (async () => {
    const jobs = [];
    for (const id of ids) {
      try {
        const [job, history] = await Promise.all([api(`/jobs/${id}`, { signal: abort.signal }), api(`/jobs/${id}/history`, { signal: abort.signal })]);
        jobs.push({ ...job, history: history.data });
      } catch (error) {
        if (abort.signal.aborted) return;
        jobs.push({ id, missing: explain(error) });
      }
    }
    const found = jobs.filter((j) => !j.missing);
    const longest = Math.max(0, ...found.map((j) => j.history.length));
    const x = Array.from({ length: longest }, (_, i) => i + 1);
    const ys = found.map((j) => x.map((g) => j.history.find((r) => r.generation === g)?.best_cost ?? null));
    if (found.length) lineChart(chartEl, { title: "best J per generation", xLabel: "generation", yLabel: "best J (log)", series: found.map((j) => ({ label: `#${j.id} ${j.spec.controller}` })), data: [x, ...ys], log: true });
    const head = ["", ...jobs.map((j) => h("a", { href: `#/jobs/${j.id}` }, `#${j.id}`))];
    const rows = ROWS.map(([name, cell]) => [h("strong", {}, name), ...jobs.map((j) => (j.missing ? (name === "status" ? j.missing : "") : cell(j)))]);
    fill(tableEl, table(head, rows, { class: "compare" }));
  })();
  return () => abort.abort();
}
