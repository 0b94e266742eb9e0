// The tracking of a set of gains along the job's path: POST /evaluate?series=true, then the joint
// errors ψ − ψ_ref and the end-effector's position and orientation errors over time.

import { api } from "../api.js";
import { fill, h } from "../dom.js";
import { num } from "../format.js";
import { lineChart } from "../charts.js";
import { explain } from "../ui.js";

const DEG = 180 / Math.PI;
const AUTO_SAMPLES = 10000; // simulate at once up to this many samples; a longer path waits for a click

function errors(series) {
  const joints = [0, 1, 2, 3, 4, 5].map((j) => series.psi.map((row, k) => (row[j] === null ? null : (row[j] - series.psi_ref[k][j]) * DEG)));
  const position = series.X.map((row, k) => (row[0] === null ? null : 1000 * Math.hypot(row[0] - series.X_ref[k][0], row[1] - series.X_ref[k][1], row[2] - series.X_ref[k][2])));
  const orientation = series.X.map((row, k) => (row[3] === null ? null : DEG * Math.hypot(row[3] - series.X_ref[k][3], row[4] - series.X_ref[k][4], row[5] - series.X_ref[k][5])));
  return { joints, position, orientation };
}

function draw(el, answer) {
  const { t } = answer.series;
  const e = errors(answer.series);
  const jointsEl = h("div", { class: "chart", id: "tracking-joints" });
  const poseEl = h("div", { class: "chart", id: "tracking-pose" });
  fill(
    el,
    h("p", { class: "muted" }, `Simulated ${t.length} samples on the ${answer.engine} engine: J = ${num(answer.cost)}, e_MS = ${num(answer.e_ms)} deg²${answer.diverged ? ", diverged" : ""}.`),
    jointsEl,
    poseEl,
  );
  lineChart(jointsEl, {
    title: "Joint errors ψ − ψ_ref",
    xLabel: "t [s]",
    yLabel: "[deg]",
    series: [1, 2, 3, 4, 5, 6].map((j) => ({ label: `joint ${j}` })),
    data: [t, ...e.joints],
    height: 240,
  });
  lineChart(poseEl, {
    title: "End-effector error",
    xLabel: "t [s]",
    yLabel: "[mm] · [deg]",
    series: [{ label: "position |Δp| [mm]" }, { label: "orientation |Δθ| [deg]" }],
    data: [t, e.position, e.orientation],
    height: 240,
  });
}

/** Show in `el` the tracking of `gains` under `controller` on `scenario` (a job spec's scenario). */
export function tracking(el, { controller, scenario, gains }) {
  const run = async () => {
    fill(el, h("p", { class: "muted" }, "Simulating the tracking…"));
    try {
      const answer = await api("/evaluate?series=true", { method: "POST", body: { controller, scenario, gains } });
      draw(el, answer);
    } catch (error) {
      fill(el, h("p", { class: "error" }, `The tracking could not be simulated: ${explain(error)}`));
    }
  };
  const samples = scenario.duration === null ? Infinity : scenario.duration / scenario.sample_time;
  if (samples <= AUTO_SAMPLES) run();
  else fill(el, h("button", { type: "button", id: "tracking-run", onclick: run }, "Simulate the tracking of these gains"));
}
