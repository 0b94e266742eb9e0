// The workers the store has seen: name, start, last heartbeat, alive, current job (refreshed every 2 s).

import { api } from "../api.js";
import { fill, h, table } from "../dom.js";
import { ago, when } from "../format.js";
import { every, explain, say } from "../ui.js";

export function workersView(el) {
  const body = h("div", { id: "workers-table" }, h("p", { class: "muted" }, "Loading…"));
  fill(el, h("h1", {}, "Workers"), body);
  return every(2, async () => {
    let page;
    try {
      page = await api("/workers");
    } catch (error) {
      if (error.status !== 401) say(`Could not list the workers: ${explain(error)}`);
      return;
    }
    const rows = page.data.map((w) => [
      w.name,
      when(w.started_at),
      ago(w.last_heartbeat_at),
      h("span", { class: w.alive ? "ok" : "warning" }, w.alive ? "alive" : "silent"),
      w.job_id === null ? "idle" : h("a", { href: `#/jobs/${w.job_id}` }, `#${w.job_id}`),
    ]);
    fill(body, page.count ? table(["name", "started", "last heartbeat", "state", "current job"], rows, { class: "workers" }) : h("p", { class: "muted" }, "No worker seen yet: start one with `hexarot-tune worker`."));
  });
}
