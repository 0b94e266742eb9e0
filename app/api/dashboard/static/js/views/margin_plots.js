// The margins' two plots of a job's gains (GET /jobs/{id}/margins/curves: the acceptance report's
// own curves) and the report itself, fetched with the token and opened as a blob: a link cannot
// carry the Authorization header.

import { ApiError, api, getToken } from "../api.js";
import { fill, h } from "../dom.js";
import { lineChart, PALETTE } from "../charts.js";
import { num } from "../format.js";
import { explain, say } from "../ui.js";

const JOINTS = [1, 2, 3, 4, 5, 6];

// The report's default thresholds (app/acceptance/verdicts.py; a test ties the two), drawn for a
// job that asks for no margin; a job with margin constraints has its own limits drawn instead.
export const REPORT_THRESHOLDS = { disk_gain_margin_min_db: 6, disk_phase_margin_min_deg: 45 };

// The balanced disk's margins and its α, both ways (sim.margins.disk, workers.tuning.margin_bound)
const alphaOfDb = (db) => (2 * (10 ** (db / 20) - 1)) / (10 ** (db / 20) + 1);
const alphaOfDeg = (deg) => 2 * Math.tan((deg * Math.PI) / 360);
const dbOfAlpha = (alpha) => (alpha >= 2 ? Infinity : 20 * Math.log10((2 + alpha) / (2 - alpha)));

/** The threshold lines of a job's constraints: [{label, alpha, db}], the job's own margin limits or the report's defaults. */
export function thresholds(constraints) {
  const c = constraints || {};
  const own = [c.disk_gain_margin_min_db, c.disk_phase_margin_min_deg].some((v) => v !== null && v !== undefined);
  const limits = own ? c : REPORT_THRESHOLDS;
  const whose = own ? "the job's limit" : "the report's default";
  const out = [];
  const gm = limits.disk_gain_margin_min_db;
  if (gm !== null && gm !== undefined) out.push({ label: `${num(gm, 3)} dB gain margin (${whose}, α ${num(alphaOfDb(gm), 3)})`, alpha: alphaOfDb(gm), db: gm });
  const pm = limits.disk_phase_margin_min_deg;
  if (pm !== null && pm !== undefined) {
    const alpha = alphaOfDeg(pm);
    out.push({ label: `${num(pm, 3)}° phase margin (${whose}, α ${num(alpha, 3)}, ${num(dbOfAlpha(alpha), 3)} dB)`, alpha, db: dbOfAlpha(alpha) });
  }
  return out;
}

const LINE_STYLES = [
  { stroke: "#555", dash: [8, 4], width: 1.5 },
  { stroke: "#b00", dash: [3, 3], width: 1.5 },
];

// A threshold as a series of its own: the same value at every x, dashed
function lineSeries(lines, key, xs) {
  const shown = lines.filter((line) => Number.isFinite(line[key]));
  return {
    series: shown.map((line, i) => ({ label: line.label, ...LINE_STYLES[i % LINE_STYLES.length] })),
    data: shown.map((line) => xs.map(() => line[key])),
    values: shown.map((line) => line[key]),
  };
}

function frequencyChart(el, c, worstTime, lines) {
  const series = [
    ...JOINTS.map((j) => ({ label: `joint ${j} alone`, width: 1 })),
    { label: "all six loops (μ bound)", stroke: "#000", width: 2.5 },
  ];
  const data = [c.frequency_hz, ...JOINTS.map((j) => c.joint_alpha.map((row) => row[j - 1])), c.multiloop_alpha];
  if (c.control_alpha) {
    series.push({ label: "python-control (AB13MD)", stroke: PALETTE[6], dash: [2, 3], width: 2 });
    data.push(c.control_alpha);
  }
  const limits = lineSeries(lines, "alpha", c.frequency_hz);
  el.dataset.thresholds = JSON.stringify(limits.values);
  lineChart(el, { title: `Disk margin α against frequency at the worst pose (t = ${num(worstTime, 3)} s)`, xLabel: "frequency [Hz]", yLabel: "disk margin α (log)", series: [...series, ...limits.series], data: [...data, ...limits.data], log: true, logX: true });
}

function pathChart(el, c, lines) {
  const series = JOINTS.map((j) => ({ label: `joint ${j}`, points: true, width: 1 }));
  const data = [c.times, ...JOINTS.map((j) => c.path_gain_margin_db.map((row) => row[j - 1]))];
  const limits = lineSeries(lines, "db", c.times);
  el.dataset.thresholds = JSON.stringify(limits.values);
  lineChart(el, { title: "Disk gain margin along the path (each loop alone, minimum over the frequencies)", xLabel: "t [s] (frozen pose)", yLabel: "disk gain margin [dB]", series: [...series, ...limits.series], data: [...data, ...limits.data] });
}

/** Draw the margins' two plots of job `id`'s reported gains into `el` (a line instead for an unstable loop). */
export async function marginPlots(el, id, { signal } = {}) {
  fill(el, h("h2", {}, "Margin plots"), h("p", { class: "muted" }, "Computing the margins' curves…"));
  let answer, job;
  try {
    [answer, job] = await Promise.all([api(`/jobs/${id}/margins/curves`, { signal }), api(`/jobs/${id}`, { signal })]);
  } catch (error) {
    if (!signal?.aborted) fill(el, h("h2", {}, "Margin plots"), h("p", { class: "error" }, explain(error)));
    return;
  }
  if (!answer.curves) {
    fill(el, h("h2", {}, "Margin plots"), h("p", { class: "warning margin-plots-none" }, `No curves: the linearised loop of ${answer.which} is unstable (largest spectral radius ${num(answer.spectral_radius_max)} ≥ 1).`));
    return;
  }
  const c = answer.curves;
  const frequencyEl = h("div", { class: "chart", id: "margin-frequency", "data-points": "0" });
  const pathEl = h("div", { class: "chart", id: "margin-path", "data-points": "0" });
  fill(
    el,
    h("h2", {}, "Margin plots"),
    h("p", { class: "muted" }, `Of ${answer.which}. ${c.control_note}.`),
    frequencyEl,
    pathEl,
  );
  const lines = thresholds(job.spec?.constraints);
  frequencyChart(frequencyEl, c, answer.worst_time, lines);
  pathChart(pathEl, c, lines);
}

/** Fetch job `id`'s acceptance report (with the token, if any) and open it in a new tab as a blob. */
export async function openReport(id) {
  const headers = { Accept: "text/html" };
  const token = getToken();
  if (token) headers.Authorization = `Bearer ${token}`;
  try {
    const response = await fetch(`/jobs/${id}/report`, { headers });
    if (!response.ok) {
      let detail = response.statusText;
      try {
        detail = (await response.json()).detail ?? detail;
      } catch {
        // not JSON: the status line
      }
      if (response.status === 401) document.dispatchEvent(new CustomEvent("token-needed"));
      throw new ApiError(response.status, detail);
    }
    const url = URL.createObjectURL(await response.blob());
    const tab = window.open(url, "_blank");
    if (!tab) say("The browser blocked the report's tab: allow pop-ups for this page.");
    // the tab has read the blob by then; the URL is freed once it no longer needs it
    setTimeout(() => URL.revokeObjectURL(url), 60_000);
  } catch (error) {
    say(`The report of job ${id}: ${explain(error)}`);
  }
}
