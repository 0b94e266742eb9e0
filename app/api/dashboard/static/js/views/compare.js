// Compare: the convergence of several jobs overlaid (best J per generation, each curve labelled by
// what sets its job apart) and their goals, results and gains side by side, the rows that differ marked.

import { api } from "../api.js";
import { fill, h, table } from "../dom.js";
import { num, percent } from "../format.js";
import { lineChart } from "../charts.js";
import { constraintsText, objectiveText, scenarioSetText } from "../goals.js";
import { explain } from "../ui.js";
import { statusBadges } from "./jobs.js";

function parseIds(text) {
  return [...new Set((text.match(/\d+/g) || []).map(Number).filter((n) => n > 0))];
}

const robotText = (j) => (Object.keys(j.spec.scenario.robot || {}).length ? `custom: ${Object.entries(j.spec.scenario.robot).map(([k, v]) => `${k} ${JSON.stringify(v)}`).join(", ")}` : "default");
const controllerText = (j) => j.spec.controller + (j.spec.controller === "fic" ? ` (${j.spec.scenario.fic_form})` : "");
const worst = (values) => (values ? num(Math.max(...values)) : "—");

function feasibleText(j) {
  if (!j.result) return "—";
  if (!Object.values(j.spec.constraints ?? {}).some((v) => v !== null)) return "no constraints";
  const missed = Object.entries(j.result.constraint_violation || {}).filter(([, v]) => v === null || v > 0);
  return j.result.feasible ? "yes" : `no: ${missed.map(([name, v]) => `${name} missed by ${num(v)}`).join(", ")}`;
}

// [label, the cell of a job, what the curve's label says of the job when this row differs (null: nothing)]
const ROWS = [
  ["status", (j) => statusBadges(j), null],
  ["controller", controllerText, controllerText],
  ["path", (j) => j.spec.scenario.trajectory + (j.spec.scenario.duration ? ` (${j.spec.scenario.duration} s)` : ""), (j) => j.spec.scenario.trajectory],
  ["layout", (j) => j.spec.layout, (j) => `${j.spec.layout} gains`],
  ["objective · optimiser", (j) => objectiveText(j.spec), (j) => objectiveText(j.spec)],
  ["constraints", (j) => constraintsText(j.spec), (j) => constraintsText(j.spec)],
  ["scenario set", (j) => scenarioSetText(j.spec), (j) => scenarioSetText(j.spec).split(":")[0]],
  ["robot", robotText, robotText],
  ["population × generations", (j) => `${j.spec.ga.population} × ${j.spec.ga.generations}`, (j) => `${j.spec.ga.population} × ${j.spec.ga.generations}`],
  ["seed", (j) => String(j.spec.ga.seed), (j) => `seed ${j.spec.ga.seed}`],
  ["best J", (j) => num(j.result?.cost ?? j.progress.best_cost), null],
  ["e_MS [deg²]", (j) => num(j.result?.e_ms), null],
  ["effort E", (j) => num(j.result?.effort), null],
  ["peak torque [N·m]", (j) => worst(j.result?.torque_peak), null],
  ["RMS torque [N·m]", (j) => worst(j.result?.torque_rms), null],
  ["saturation", (j) => (j.result ? `${percent(j.result.saturation)} of samples clipped` : "—"), null],
  ["feasible", feasibleText, null],
  ["validation mean J", (j) => num(j.result?.validation?.mean), null],
  ["warnings", (j) => (j.warnings ?? []).map((w) => w.code).join(", ") || "none", null],
  ["compute time [s]", (j) => num(j.history.at(-1)?.elapsed_s, 3), null],
];

/** The gains' rows: each gain of any job, its six values (one where the joints share it). */
function gainRows(jobs) {
  const names = [...new Set(jobs.flatMap((j) => Object.keys(j.result?.gains ?? j.progress?.best_gains ?? {})))];
  return names.map((name) => [
    `${name} [SI]`,
    (j) => {
      const values = (j.result?.gains ?? j.progress?.best_gains ?? {})[name];
      if (!values) return "—";
      return new Set(values).size === 1 ? `${num(values[0], 5)} (all joints)` : values.map((v) => num(v, 4)).join(", ");
    },
    null,
  ]);
}

const text = (cell) => (cell instanceof Node ? cell.textContent : String(cell));

/** Each job's curve label: `#id` and what of it differs from the other jobs (its seed if nothing else does). */
export function curveLabels(jobs) {
  const differing = ROWS.filter(([, cell, says]) => says && new Set(jobs.map((j) => text(cell(j)))).size > 1);
  const chosen = differing.filter(([name]) => name !== "seed").length ? differing.filter(([name]) => name !== "seed") : differing;
  return jobs.map((j) => [`#${j.id}`, ...chosen.map(([, , says]) => says(j))].join(" · "));
}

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
    const labels = curveLabels(found);
    if (found.length) lineChart(chartEl, { title: "best J per generation", xLabel: "generation", yLabel: "best J (log)", series: labels.map((label) => ({ label })), data: [x, ...ys], log: true });
    const head = ["", "", ...jobs.map((j) => h("a", { href: `#/jobs/${j.id}` }, `#${j.id}`))];
    const rows = [...ROWS, ...gainRows(found)].map(([name, cell]) => {
      const cells = jobs.map((j) => (j.missing ? (name === "status" ? j.missing : "") : cell(j)));
      const differs = new Set(found.map((j) => text(cell(j)))).size > 1;
      return h("tr", { class: differs ? "differs" : null, "data-row": name }, h("td", { class: "differs-mark", title: differs ? "differs between the jobs" : null }, differs ? "≠" : ""), h("td", {}, h("strong", {}, name)), cells.map((c) => h("td", {}, c)));
    });
    fill(tableEl, table(head, rows, { class: "compare" }), h("p", { class: "muted" }, "≠: the row differs between the jobs."));
  })();
  return () => abort.abort();
}
