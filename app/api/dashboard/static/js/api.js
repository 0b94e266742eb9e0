// The service's data routes, with the token (if one is set) as a Bearer header: never in a URL.
// The token lives in sessionStorage: kept while the tab lives, gone when the browser session ends.

const TOKEN_KEY = "hexarot-tune.token";

export function getToken() {
  return sessionStorage.getItem(TOKEN_KEY);
}

export function setToken(token) {
  sessionStorage.setItem(TOKEN_KEY, token);
  document.dispatchEvent(new CustomEvent("token-changed"));
}

export function clearToken() {
  sessionStorage.removeItem(TOKEN_KEY);
  document.dispatchEvent(new CustomEvent("token-changed"));
}

/** An answer that was not 2xx: `status`, and `detail` as the service gave it (a string, or 422 items). */
export class ApiError extends Error {
  constructor(status, detail) {
    super(typeof detail === "string" ? detail : `HTTP ${status}`);
    this.status = status;
    this.detail = detail;
  }
}

function headers(extra = {}) {
  const all = { Accept: "application/json", ...extra };
  const token = getToken();
  if (token) all.Authorization = `Bearer ${token}`;
  return all;
}

async function failure(response) {
  let detail = response.statusText || `HTTP ${response.status}`;
  try {
    const body = await response.json();
    if (body && body.detail !== undefined) detail = body.detail;
  } catch {
    // not JSON: keep the status line
  }
  if (response.status === 401) document.dispatchEvent(new CustomEvent("token-needed"));
  return new ApiError(response.status, detail);
}

/** `method path` with a JSON `body`; resolves to the parsed answer (null for 204), rejects with ApiError. */
export async function api(path, { method = "GET", body, signal } = {}) {
  const init = { method, signal, headers: headers() };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    init.headers["Content-Type"] = "application/json";
  }
  const response = await fetch(path, init);
  if (!response.ok) throw await failure(response);
  return response.status === 204 ? null : response.json();
}

/** Split an SSE byte stream into events `{event, id, data}` (data parsed as JSON). */
export function sseParser(onEvent) {
  let buffer = "";
  let event = { event: "message", id: null, data: [] };
  return (chunk) => {
    buffer += chunk;
    const lines = buffer.split(/\r\n|\r|\n/);
    buffer = lines.pop();
    for (const line of lines) {
      if (line === "") {
        if (event.data.length) onEvent({ event: event.event, id: event.id, data: JSON.parse(event.data.join("\n")) });
        event = { event: "message", id: null, data: [] };
      } else if (!line.startsWith(":")) {
        const colon = line.indexOf(":");
        const field = colon < 0 ? line : line.slice(0, colon);
        const value = colon < 0 ? "" : line.slice(colon + 1).replace(/^ /, "");
        if (field === "data") event.data.push(value);
        else if (field === "event") event.event = value;
        else if (field === "id") event.id = value;
      }
    }
  };
}

/** The answers of a service that is not there yet (a proxy without it, a store not ready): it is retried. */
const UNREACHABLE_STATUS = new Set([502, 503, 504]);

/**
 * Follow GET `path` (server-sent events) over fetch, so that the token can go in a header (an
 * EventSource cannot send one). Calls `onEvent({event, id, data})`; reconnects after a dropped
 * connection with Last-Event-ID, until the stream ends by itself (the job's `final`) or `signal` aborts.
 * Calls `onConnection(false)` when a reconnection finds the service unreachable (no answer, or a
 * 502–504), and `onConnection(true)` when it answers again; a stream that breaks and reconnects at
 * once is not reported.
 */
export async function streamEvents(path, onEvent, { signal, lastEventId = 0, onConnection = () => {} } = {}) {
  let last = lastEventId;
  let reachable = true;
  const reach = (answers) => {
    if (answers === reachable || signal?.aborted) return;
    reachable = answers;
    onConnection(answers);
  };
  for (let attempt = 0; !signal?.aborted; attempt++) {
    let ended = false;
    try {
      const extra = { Accept: "text/event-stream" };
      if (last) extra["Last-Event-ID"] = String(last);
      const response = await fetch(path, { headers: headers(extra), signal }).catch((error) => {
        reach(false); // refused, reset or timed out: fetch gives a TypeError without the reason
        throw error;
      });
      if (!response.ok) {
        if (UNREACHABLE_STATUS.has(response.status)) reach(false);
        throw await failure(response);
      }
      reach(true);
      const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
      const feed = sseParser((ev) => {
        if (ev.id) last = Number(ev.id);
        if (ev.event === "final" || ev.event === "error") ended = true;
        onEvent(ev);
      });
      attempt = 0;
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        feed(value);
      }
      if (ended) return;
    } catch (error) {
      if (signal?.aborted) return;
      if (error instanceof ApiError && error.status < 500) throw error;
    }
    await new Promise((resolve) => setTimeout(resolve, Math.min(5000, 250 * 2 ** attempt)));
  }
}
