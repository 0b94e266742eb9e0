// A pareto job's front: J against E, its knee marked, each point selectable to show its gains,
// figures and tracking beside the chart (the knee's at first).

import { api } from "../api.js";
import { fill, h, table } from "../dom.js";
import { download, gainsToml, num, percent } from "../format.js";
import { scatterChart } from "../charts.js";
import { explain } from "../ui.js";
import { resultBlock } from "./figures.js";
import { tracking } from "./tracking.js";

function scaled(values) {
  const low = Math.min(...values);
  const high = Math.max(...values);
  return values.map((v) => (high === low ? 0 : (v - low) / (high - low)));
}

/**
 * The knee of a front (points sorted by J, each with cost J and effort E): the point nearest the
 * utopia point in J and E each scaled over the front to [0, 1], a tie going to the lower J; the
 * command line's knee (app/cli/front.py) and `plot`'s.
 */
export function kneeIndex(points) {
  const j = scaled(points.map((p) => p.cost));
  const e = scaled(points.map((p) => p.effort));
  let best = 0;
  for (let i = 1; i < points.length; i++) {
    const d = Math.hypot(j[i], e[i]);
    const dBest = Math.hypot(j[best], e[best]);
    if (d < dBest || (d === dBest && points[i].cost < points[best].cost)) best = i;
  }
  return best;
}

/** "lowest J", "knee", "lowest E" (or several of them) for point i of a front of n points, "" for the others. */
function role(i, knee, n) {
  const names = [];
  if (i === 0) names.push("lowest J");
  if (i === knee) names.push("knee");
  if (i === n - 1 && n > 1) names.push("lowest E");
  return names.join(", ");
}

/** Fill `el` with the front of the pareto job `job` (fails soft where the service has no front). */
export async function front(el, job) {
  fill(el, h("h2", {}, "Pareto front"), h("p", { class: "muted", id: "front-loading" }, "Loading the front…"));
  let points;
  try {
    points = (await api(`/jobs/${job.id}/front`)).data;
  } catch (error) {
    const why = error.status === 404 || error.status === 409 ? "this service has no front for the job" : explain(error);
    fill(el, h("h2", {}, "Pareto front"), h("p", { class: "muted" }, `No front to show: ${why}.`));
    return;
  }
  if (!points.length) {
    fill(el, h("h2", {}, "Pareto front"), h("p", { class: "muted" }, "The front is empty until the first generation ends."));
    return;
  }
  const chartEl = h("div", { class: "chart", id: "front-chart" });
  const detail = h("div", { id: "front-point", class: "front-detail" });
  const knee = kneeIndex(points);
  let chart = null;
  const pick = (i) => {
    chart?.select(i);
    for (const tr of rows.querySelectorAll("tr[data-point]")) tr.classList.toggle("selected", Number(tr.dataset.point) === i);
    const point = points[i];
    const trackEl = h("div", { id: "front-tracking" });
    const exportPoint = () => download(`job-${job.id}-point-${i + 1}-gains.toml`, gainsToml(job, [i + 1, point]));
    fill(
      detail,
      h("h3", {}, `Point ${i + 1} of ${points.length}${role(i, knee, points.length) ? ` (${role(i, knee, points.length)})` : ""}: J = ${num(point.cost)}, E = ${num(point.effort)}`),
      h("div", { class: "actions" }, job.result ? h("button", { type: "button", id: "point-export", onclick: exportPoint }, "Export this point's gains (TOML)") : null),
      resultBlock(point, job.spec),
      h("h3", {}, "Tracking"),
      trackEl,
    );
    tracking(trackEl, { controller: job.spec.controller, scenario: job.spec.scenario, gains: point.gains });
  };
  const rows = table(
    ["point", "", "J", "E", "e_MS [deg²]", "peak torque [N·m]", "saturation", ""],
    points.map((p, i) =>
      h(
        "tr",
        { "data-point": i, class: i === knee ? "knee" : null },
        h("td", {}, String(i + 1)),
        h("td", {}, role(i, knee, points.length)),
        h("td", { class: "num" }, num(p.cost)),
        h("td", { class: "num" }, num(p.effort)),
        h("td", { class: "num" }, num(p.e_ms)),
        h("td", { class: "num" }, num(Math.max(...p.torque_peak))),
        h("td", { class: "num" }, percent(p.saturation)),
        h("td", {}, h("button", { type: "button", class: "small", onclick: () => pick(i) }, "show")),
      ),
    ),
    { class: "front" },
  );
  fill(
    el,
    h("h2", {}, `Pareto front (${points.length} points; the knee is point ${knee + 1})`),
    h("div", { class: "front-layout" }, chartEl, detail),
    h("details", {}, h("summary", {}, "The points"), rows),
  );
  chart = scatterChart(chartEl, { title: "J against effort E (the knee filled)", xLabel: "effort E", yLabel: "J", x: points.map((p) => p.effort), y: points.map((p) => p.cost), onPick: pick, knee });
  pick(knee);
}
