// The dashboard: one page, views chosen by the URL's fragment (#/jobs, #/jobs/12, #/submit,
// #/compare?ids=1,2, #/workers). Each view returns a function that stops its timers and streams.

import { clearToken, getToken, setToken } from "./api.js";
import { fill, h } from "./dom.js";
import { say } from "./ui.js";
import { compareView } from "./views/compare.js";
import { jobView } from "./views/job.js";
import { jobsView } from "./views/jobs.js";
import { submitView } from "./views/submit.js";
import { workersView } from "./views/workers.js";

const ROUTES = [
  [/^#?\/?(jobs)?$/, "jobs", () => jobsView],
  [/^#\/jobs\/(\d+)$/, "jobs", (m) => (el, q) => jobView(el, Number(m[1]), q)],
  [/^#\/submit$/, "submit", () => submitView],
  [/^#\/compare$/, "compare", () => compareView],
  [/^#\/workers$/, "workers", () => workersView],
];

let stop = null;

function route() {
  if (stop) stop();
  stop = null;
  const [path, query = ""] = location.hash.split("?");
  const view = document.getElementById("view");
  const params = new URLSearchParams(query);
  for (const [pattern, nav, make] of ROUTES) {
    const match = path.match(pattern);
    if (!match) continue;
    for (const link of document.querySelectorAll("[data-nav]")) link.classList.toggle("active", link.dataset.nav === nav);
    fill(view);
    stop = make(match)(view, params) || null;
    return;
  }
  fill(view, h("p", {}, "No such page. ", h("a", { href: "#/jobs" }, "See the jobs.")));
}

function tokenUi() {
  const form = document.getElementById("token-form");
  const input = document.getElementById("token-input");
  const show = () => {
    form.hidden = false;
    input.value = "";
    input.focus();
  };
  const state = () => {
    const has = Boolean(getToken());
    document.getElementById("token-state").textContent = has ? "token set" : "no token";
    document.getElementById("token-clear").hidden = !has;
    document.getElementById("token-set").textContent = has ? "Change token" : "Set token";
  };
  document.getElementById("token-set").addEventListener("click", show);
  document.getElementById("token-clear").addEventListener("click", () => clearToken());
  document.getElementById("token-cancel").addEventListener("click", () => (form.hidden = true));
  form.addEventListener("submit", (event) => {
    event.preventDefault(); // the token never goes into a URL, not even this form's
    if (!input.value) return;
    setToken(input.value);
    input.value = "";
    form.hidden = true;
  });
  document.addEventListener("token-needed", () => {
    say(getToken() ? "The service refused this token: set the right one." : "The service needs a token.");
    if (form.hidden) show();
  });
  document.addEventListener("token-changed", () => {
    state();
    say(null);
    route();
  });
  state();
}

tokenUi();
window.addEventListener("hashchange", route);
route();
