// What every view shares: the form's choices (the service's own lists) and the banner.

/** The plant's and the spec's choices, written into the page by the service. */
export const CHOICES = JSON.parse(document.getElementById("choices").textContent);

/** Say `message` in the banner at the top (kind: "error" or "info"); null hides it. */
export function say(message, kind = "error") {
  const banner = document.getElementById("banner");
  banner.hidden = !message;
  banner.className = `banner ${kind}`;
  banner.textContent = message || "";
}

/** The message of an error for a person: the service's detail, or what went wrong. */
export function explain(error) {
  if (Array.isArray(error.detail)) return error.detail.map((d) => `${(d.loc || []).slice(1).join(".")}: ${d.msg}`).join("; ");
  return error.detail || error.message || String(error);
}

/** Run `fn` now and every `seconds` while the view lives; returns the stop function. */
export function every(seconds, fn) {
  let timer = null;
  let stopped = false;
  const tick = async () => {
    try {
      await fn();
    } finally {
      if (!stopped) timer = setTimeout(tick, seconds * 1000);
    }
  };
  tick();
  return () => {
    stopped = true;
    clearTimeout(timer);
  };
}

/** Describe a job in a few words: controller, FIC form, path, objective. */
export function jobSummary(job) {
  const s = job.spec;
  const form = s.controller === "fic" ? ` (${s.scenario.fic_form})` : "";
  return `${s.controller}${form} on ${s.scenario.trajectory}, ${s.objective?.kind ?? "eq12"}`;
}
