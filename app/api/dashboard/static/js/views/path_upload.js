// The submit form's path upload: a path file (waypoints as CSV, header t,x,y,z,roll,pitch,yaw) is
// sent to POST /paths/check, which reads it as the command line does; its answer is drawn here (the
// sampled path in three views, x-y, x-z and y-z, the waypoints marked) with its messages: a line the
// file gets wrong, what a submission would refuse (a waypoint out of reach), its warnings (a torque
// above τ_max). A job submitted with a checked file tunes on its waypoints.

import { api } from "../api.js";
import { fill, h } from "../dom.js";
import { explain } from "../ui.js";

const UNITS = [
  ["m,rad", "m and rad"],
  ["mm,deg", "mm and deg"],
];
const VIEWS = [
  ["x", "y", 0, 1],
  ["x", "z", 0, 2],
  ["y", "z", 1, 2],
];
const SIZE = { width: 300, height: 220, margin: 34 };

/** [first, last] of `values` widened to at least `span` around their middle. */
function range(values, span) {
  let lo = Math.min(...values);
  let hi = Math.max(...values);
  if (hi - lo < span) {
    const mid = (lo + hi) / 2;
    lo = mid - span / 2;
    hi = mid + span / 2;
  }
  return [lo, hi];
}

/** One view of the path on a canvas: `line` and `points` are [a, b] pairs in mm, one scale for both axes. */
function drawView(canvas, [a, b], line, points) {
  const ctx = canvas.getContext("2d");
  const { width, height, margin } = SIZE;
  ctx.clearRect(0, 0, width, height);
  const all = line.concat(points);
  const [a0, a1] = range(all.map((p) => p[0]), 1);
  const [b0, b1] = range(all.map((p) => p[1]), 1);
  const scale = Math.min((width - 2 * margin) / (a1 - a0), (height - 2 * margin) / (b1 - b0));
  const ac = (a0 + a1) / 2;
  const bc = (b0 + b1) / 2;
  const x = (v) => width / 2 + (v - ac) * scale;
  const y = (v) => height / 2 - (v - bc) * scale;
  ctx.strokeStyle = "#ccc";
  ctx.strokeRect(margin / 2, margin / 2, width - margin, height - margin);
  ctx.fillStyle = "#555";
  ctx.font = "11px sans-serif";
  ctx.fillText(`${a} [mm]  ${a0.toFixed(0)} … ${a1.toFixed(0)}`, margin / 2, height - 4);
  ctx.save();
  ctx.translate(11, height - margin / 2);
  ctx.rotate(-Math.PI / 2);
  ctx.fillText(`${b} [mm]  ${b0.toFixed(0)} … ${b1.toFixed(0)}`, 0, 0);
  ctx.restore();
  ctx.strokeStyle = "#1f77b4";
  ctx.lineWidth = 1.6;
  ctx.beginPath();
  line.forEach(([u, v], i) => (i ? ctx.lineTo(x(u), y(v)) : ctx.moveTo(x(u), y(v))));
  ctx.stroke();
  ctx.fillStyle = "#ff7f0e";
  for (const [u, v] of points) {
    ctx.beginPath();
    ctx.arc(x(u), y(v), 3, 0, 2 * Math.PI);
    ctx.fill();
  }
}

const fmt = (value, digits = 3) => Number(value).toPrecision(digits);

function summary(report) {
  const parts = [`${report.waypoints.length} waypoints, ${report.duration} s (${report.samples} samples)`];
  if (report.peak_speed !== null) parts.push(`peak speed ${fmt(report.peak_speed)} m/s`);
  if (report.peak_joint_speed !== null) parts.push(`peak joint speed ${fmt((report.peak_joint_speed * 180) / Math.PI)} °/s`);
  if (report.peak_torque !== null) {
    const limit = report.tau_max === null ? "" : ` of τ_max ${report.tau_max} N·m`;
    parts.push(`peak torque ${fmt(report.peak_torque, 4)} N·m at joint ${report.peak_torque_joint}${limit}`);
  }
  return parts.join(" · ");
}

/**
 * The upload, for the submit form. `scenario()` gives the form's scenario fields (duration, …) the
 * file is checked with. Returns `element` (to place in the form), `paths` (the spec fields whose
 * 422 messages belong beside it), `apply(spec)` (puts the checked waypoints into `spec`; false
 * while the chosen file is not a path, whose message is then shown) and `show(message)`.
 */
export function pathUpload({ scenario = () => ({}), pathSelect = null } = {}) {
  const file = h("input", { id: "field-path-file", type: "file", accept: ".csv,text/csv,text/plain" });
  const units = h("select", { id: "field-path-units" }, UNITS.map(([value, label]) => h("option", { value }, label)));
  const remove = h("button", { type: "button", id: "path-remove", hidden: true }, "Remove the file");
  const error = h("span", { class: "field-error", role: "alert", id: "path-error" });
  const messages = h("ul", { class: "path-messages", id: "path-messages" });
  const facts = h("p", { class: "hint", id: "path-summary" });
  const canvases = VIEWS.map(([a, b]) => h("canvas", { width: SIZE.width, height: SIZE.height, "data-view": `${a}-${b}`, class: "path-view" }));
  const preview = h("div", { class: "path-preview", id: "path-preview", hidden: true, "data-points": 0 }, canvases);
  const element = h(
    "div",
    { class: "field wide path-upload", "data-field": "scenario.trajectory_params" },
    h("label", { for: "field-path-file" }, "or tune on your own path: a CSV of waypoints (header t,x,y,z,roll,pitch,yaw, times in s)"),
    h("div", { class: "path-inputs" }, file, h("label", { for: "field-path-units", class: "inline" }, "units"), units, remove),
    error,
    facts,
    messages,
    preview,
  );
  let state = { rows: null, problem: null }; // rows: the checked waypoints; problem: why the file is no path

  const reset = () => {
    error.textContent = "";
    element.classList.remove("invalid");
    messages.replaceChildren();
    facts.textContent = "";
    preview.hidden = true;
    preview.dataset.points = 0;
  };
  const show = (message) => {
    element.classList.add("invalid");
    error.textContent = error.textContent ? `${error.textContent}; ${message}` : message;
  };
  let chosenPath = null; // the path the select named before a file took its place
  const pathLocked = (locked) => {
    if (!pathSelect || locked === pathSelect.disabled) return;
    if (locked) {
      chosenPath = pathSelect.value;
      pathSelect.value = "waypoints";
    } else pathSelect.value = chosenPath;
    pathSelect.disabled = locked;
  };

  const check = async () => {
    reset();
    const chosen = file.files[0];
    remove.hidden = !chosen;
    if (!chosen) {
      state = { rows: null, problem: null };
      pathLocked(false);
      return;
    }
    pathLocked(true);
    state = { rows: null, problem: "the path file is still being checked" };
    let report;
    try {
      report = await api("/paths/check", { method: "POST", body: { csv: await chosen.text(), units: units.value, scenario: scenario() } });
    } catch (failure) {
      state.problem = failure.status === 422 && Array.isArray(failure.detail) ? failure.detail.map((d) => d.msg).join("; ") : explain(failure);
      show(`${chosen.name}: ${state.problem}`);
      return;
    }
    facts.textContent = summary(report);
    fill(
      messages,
      report.errors.map((e) => h("li", { class: "bad" }, `refused: ${e.message}`)),
      report.warnings.map((w) => h("li", { class: "warn" }, `warning: ${w.message}`)),
    );
    if (report.preview) {
      const line = report.preview.X.map((pose) => pose.slice(0, 3).map((v) => v * 1000));
      const points = report.waypoints.map((row) => row.slice(1, 4).map((v) => v * 1000));
      VIEWS.forEach(([a, b, i, j], k) => drawView(canvases[k], [a, b], line.map((p) => [p[i], p[j]]), points.map((p) => [p[i], p[j]])));
      preview.hidden = false;
      preview.dataset.points = line.length;
    }
    if (report.ok) state = { rows: report.waypoints, problem: null };
    else {
      state = { rows: null, problem: report.errors.map((e) => e.message).join("; ") };
      element.classList.add("invalid");
    }
  };
  file.addEventListener("change", check);
  units.addEventListener("change", check);
  remove.addEventListener("click", () => {
    file.value = "";
    check();
  });

  return {
    element,
    paths: ["scenario.trajectory_params"],
    show,
    apply(spec) {
      if (state.problem) {
        show(`no job submitted: ${state.problem}`);
        return false;
      }
      if (state.rows) {
        spec.scenario ??= {};
        spec.scenario.trajectory = "waypoints";
        spec.scenario.trajectory_params = { waypoints: state.rows };
      }
      return true;
    },
  };
}
