// Numbers, times and files as a person reads them (degrees and percent only here, at the edge).

/** A number to `digits` significant digits; "—" for null. */
export function num(value, digits = 4) {
  if (value === null || value === undefined || Number.isNaN(value)) return "—";
  if (value === 0) return "0";
  const abs = Math.abs(value);
  if (abs >= 1e6 || abs < 1e-3) return value.toExponential(digits - 1).replace("e+", "e");
  return Number(value.toPrecision(digits)).toLocaleString("en-US", { maximumFractionDigits: 12 });
}

export function percent(share) {
  return share === null || share === undefined ? "—" : `${(100 * share).toFixed(1)} %`;
}

/** A UTC timestamp of the service as local date and time. */
export function when(iso) {
  if (!iso) return "—";
  const date = new Date(iso);
  return date.toLocaleString("en-GB", { year: "numeric", month: "short", day: "2-digit", hour: "2-digit", minute: "2-digit", second: "2-digit" });
}

/** How long ago `iso` was, e.g. "3 s ago". */
export function ago(iso, now = Date.now()) {
  if (!iso) return "—";
  const seconds = Math.max(0, (now - new Date(iso).getTime()) / 1000);
  if (seconds < 90) return `${seconds.toFixed(seconds < 10 ? 1 : 0)} s ago`;
  if (seconds < 5400) return `${Math.round(seconds / 60)} min ago`;
  return `${(seconds / 3600).toFixed(1)} h ago`;
}

// ----------------------------------------------------------------------------- TOML
// JSON does not tell 2000.0 from 2000: the gains and costs are floats, other integral numbers integers
const FLOATS = new Set(["cost", "e_ms", "validation_cost"]);

const isTable = (v) => v !== null && typeof v === "object" && !Array.isArray(v);

function tomlValue(value, float = false) {
  if (typeof value === "string") return JSON.stringify(value);
  if (typeof value === "boolean") return String(value);
  if (typeof value === "number") {
    // JS's shortest repr round-trips a float64, as Python's does
    const text = String(value);
    return float && Number.isInteger(value) && !/e/.test(text) ? `${text}.0` : text;
  }
  if (Array.isArray(value)) return `[${value.map((v) => tomlValue(v, float)).join(", ")}]`;
  if (isTable(value)) {
    // a table inside an array (a robust set's paths): inline, its nulls and empty tables left out
    const items = Object.entries(value).filter(([, v]) => v !== null && !(isTable(v) && Object.keys(v).length === 0));
    return `{ ${items.map(([k, v]) => `${k} = ${tomlValue(v)}`).join(", ")} }`;
  }
  throw new Error(`no TOML for ${value}`);
}

function tomlTable(object, path) {
  const lines = [];
  const tables = [];
  for (const [key, value] of Object.entries(object)) {
    if (value === null || (isTable(value) && Object.keys(value).length === 0)) continue; // TOML has no null
    if (isTable(value)) tables.push([key, value]);
    else lines.push(`${key} = ${tomlValue(value, FLOATS.has(key) || path === "gains")}`);
  }
  const out = [];
  if (path && lines.length) out.push(`[${path}]`);
  out.push(...lines);
  for (const [key, value] of tables) {
    if (out.length) out.push("");
    out.push(...tomlTable(value, path ? `${path}.${key}` : key));
  }
  return out;
}

/** The job spec's tables of what the gains were tuned for (app/cli/export.py's TUNED_FOR). */
const TUNED_FOR = ["scenario", "objective", "constraints", "robust", "validation"];

/**
 * The tuned gains of `job` as the CLI's `result --toml` writes them (format 2: with what they were
 * tuned for): its result, or `point` ([K, a point of its front], K from 1 in the front's order by
 * J), or for a job that ended without a result (cancelled, failed) the best gains found so far.
 */
export function gainsToml(job, point = null) {
  const { result, spec } = job;
  const chosen = point ? point[1] : result ?? { cost: job.progress.best_cost, gains: job.progress.best_gains };
  const doc = { format: 2, job: job.id };
  if (result) doc.spec_hash = result.spec_hash;
  Object.assign(doc, { spec_version: spec.spec_version ?? 2, controller: spec.controller, layout: spec.layout, engine: result?.engine ?? spec.scenario.engine });
  if (point) doc.point = point[0];
  doc.cost = chosen.cost;
  for (const name of ["e_ms", "effort", "saturation"]) if (chosen[name] !== undefined && chosen[name] !== null) doc[name] = chosen[name];
  if (!point && result) {
    if (result.validation) doc.validation_cost = result.validation.mean;
    doc.feasible = result.feasible ?? true;
  }
  // a front point's e_MS is null only if it diverged
  if (point) doc.diverged = chosen.e_ms === null;
  else if (result) doc.diverged = Boolean(result.diverged);
  const which = point ? `, point ${point[0]} of its Pareto front` : "";
  const header = [
    `# Gains tuned by hexarot-tune job ${job.id}${which}: ${spec.controller} controller, ${spec.layout} layout.`,
    "# [gains]: per joint (joints 1..6), SI units, as sim.evaluate takes them.",
    "# cost: J of Eq. 12; e_ms: Eq. 13 [deg^2]; effort: E; [scenario], [objective], [constraints], [robust],",
    "# [validation]: what the gains were tuned for (hexarot-tune simulate FILE runs them on it again).",
  ];
  if (!result) header.push(`# ${job.status} at generation ${job.progress.generation} of ${job.progress.generations}: the best found so far.`);
  const body = tomlTable(doc, "");
  const tables = { gains: chosen.gains };
  for (const name of TUNED_FOR) if (spec[name]) tables[name] = spec[name];
  body.push("", ...tomlTable(tables, ""));
  return `${header.join("\n")}\n${body.join("\n")}\n`;
}

/** Offer `text` as a download named `name`. */
export function download(name, text, type = "application/toml") {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const link = document.createElement("a");
  link.href = url;
  link.download = name;
  document.body.append(link);
  link.click();
  link.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
