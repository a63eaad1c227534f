// The server's HTTP API: JSON in, JSON or bytes out, one channel per layer. A newer request
// on a channel aborts the older fetch and names the same `channel`, so the server ends the
// old job too (it answers 409). Progress of the requests in flight is polled every 250 ms.

/** A request that a newer one (or a change of settings) replaced: not an error to show. */
export class Cancelled extends Error {
  constructor(what) {
    super(`cancelled: ${what}`);
    this.name = "Cancelled";
  }
}

/** An answer the server refused (status 400/403/413/500) or a server that cannot be reached. */
export class ApiError extends Error {
  constructor(message, status) {
    super(message);
    this.name = "ApiError";
    this.status = status;
  }
}

// One id per page, so two tabs never cancel each other's work.
const SESSION = Math.random().toString(36).slice(2, 10);

const active = new Map(); // channel name -> Channel, while a request is in flight
let onProgress = () => {};
let polling = null;

/** Calls `fn(channelShortName, progress)` with each /api/progress answer while work is in flight. */
export function watchProgress(fn) {
  onProgress = fn;
}

async function pollOnce() {
  for (const ch of [...active.values()]) {
    try {
      const r = await fetch(`/api/progress?channel=${encodeURIComponent(ch.name)}`);
      if (r.ok && active.get(ch.name) === ch) onProgress(ch.short, await r.json());
    } catch {
      // progress is a nicety: a missed poll is not an error
    }
  }
}

function startPolling() {
  if (polling === null) {
    polling = setInterval(() => {
      if (active.size === 0) {
        clearInterval(polling);
        polling = null;
        return;
      }
      pollOnce();
    }, 250);
  }
}

async function errorOf(r) {
  let message = `${r.status} ${r.statusText}`;
  try {
    const text = await r.text();
    try {
      const j = JSON.parse(text);
      if (j && typeof j.error === "string") message = j.error;
    } catch {
      if (text.trim()) message = text.trim().slice(0, 400);
    }
  } catch {
    // keep the status line
  }
  return message;
}

/** One layer's line to the server: at most one request in flight. */
export class Channel {
  constructor(short) {
    this.short = short;
    this.name = `${SESSION}-${short}`;
    this.ctrl = null;
  }

  /** Ends the request in flight, if any (its promise rejects with Cancelled). */
  abort() {
    if (this.ctrl) this.ctrl.abort();
    this.ctrl = null;
    active.delete(this.name);
  }

  get busy() {
    return this.ctrl !== null;
  }

  /**
   * POSTs `body` (plus this channel's name) to `path`; `as` is "json", "blob" or "bytes".
   * Rejects with Cancelled when replaced, ApiError when refused.
   */
  async post(path, body, as = "json") {
    this.abort();
    const ctrl = new AbortController();
    this.ctrl = ctrl;
    active.set(this.name, this);
    startPolling();
    try {
      let r;
      try {
        r = await fetch(path, {
          method: "POST",
          headers: { "content-type": "application/json" },
          body: JSON.stringify({ ...body, channel: this.name }),
          signal: ctrl.signal,
        });
      } catch (e) {
        if (e.name === "AbortError") throw new Cancelled(this.short);
        throw new ApiError(`cannot reach the navfield server (${e.message}); is navfield serve still running?`, 0);
      }
      if (r.status === 409) throw new Cancelled(this.short);
      if (!r.ok) throw new ApiError(await errorOf(r), r.status);
      try {
        if (as === "blob") return await r.blob();
        if (as === "bytes") return new Uint8Array(await r.arrayBuffer());
        return await r.json();
      } catch (e) {
        if (e.name === "AbortError") throw new Cancelled(this.short);
        throw new ApiError(`bad answer from ${path}: ${e.message}`, r.status);
      }
    } finally {
      if (this.ctrl === ctrl) {
        this.ctrl = null;
        active.delete(this.name);
      }
    }
  }
}

/** GET a JSON resource (no channel). */
export async function getJson(path) {
  let r;
  try {
    r = await fetch(path);
  } catch (e) {
    throw new ApiError(`cannot reach the navfield server (${e.message})`, 0);
  }
  if (!r.ok) throw new ApiError(await errorOf(r), r.status);
  return r.json();
}

/** Saves a blob (or text) as a download named `name`. */
export function download(name, data, type = "application/octet-stream") {
  const blob = data instanceof Blob ? data : new Blob([data], { type });
  const url = URL.createObjectURL(blob);
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
