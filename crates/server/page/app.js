// The explorer's state and wiring: the controls, the world being edited, one request channel
// per layer, the progressive basin map (coarse, then refined at the chosen resolution), the
// legend, exports, the share link, and <body data-state> (busy | ready | error).

import { Channel, Cancelled, getJson, watchProgress, download } from "./api.js";
import { View, planeOf, section, toPlane, fmtNum } from "./view.js";
import { Editor } from "./edit.js";
import { encodeFragment, decodeFragment } from "./share.js";
import { KPanel } from "./kpanel.js";

const $ = (role) => document.querySelector(`[data-role=${role}]`);
const K_MIN = 1,
  K_MAX = 200;
const LAYERS = ["basin", "field", "equilibria", "trajectory"];

const ui = {
  field: $("field"),
  outer: $("outer-barrier"),
  k: $("k"),
  kValue: $("k-value"),
  eta: $("eta"),
  res: $("res"),
  radius: $("radius"),
  status: $("status"),
  error: $("error"),
  legend: $("legend"),
  selection: $("selection"),
  share: $("share-url"),
  sliceBox: $("slice-box"),
  slicePlane: $("slice-plane"),
  sliceOffset: $("slice-offset"),
  trajInfo: $("trajectory-info"),
  map: $("map"),
  layer: Object.fromEntries(LAYERS.map((l) => [l, $(`layer-${l}`)])),
};

const state = {
  world: null, // the world being edited (JSON, as /api/check writes it)
  dim: 2,
  valid: null, // the last valid /api/check answer for the world as it is now
  start: null, // the trajectory's start, a world point
  palette: null,
  limits: {},
  gen: 0,
  drag: { inFlight: false, again: false },
  progress: new Map(),
};

// One channel per layer; `key` is what is drawn, `pending` what is being computed.
const layer = Object.fromEntries(
  [...LAYERS, "check", "export"].map((n) => [n, { channel: new Channel(n), key: null, pending: null, data: null }]),
);

const marks = [];
const explorer = {
  marks,
  lastBasinRequest: null,
  // 32^2: about 75 ms of the server's on eight.toml (48^2 takes 125 ms), so that the first
  // map after a drag is on screen within 150 ms on a 2-core machine (BENCHMARKS.md).
  coarseRes: 32,
  kDebounceMs: 80,
  mark(name, extra = {}) {
    marks.push({ name, t: performance.now(), gen: state.gen, ...extra });
    if (marks.length > 2000) marks.splice(0, 1000);
  },
};
window.navfieldExplorer = explorer;

const view = new View($("view"));
const editor = new Editor({
  view,
  world: () => state.world,
  plane: () => plane(),
  trajectoryOn: () => ui.layer.trajectory.checked,
  onEdit: (final) => edited(final),
  onPick: (p) => pick(p),
  onSelect: () => {
    showSelection();
    redraw();
  },
});

const kpanel = new KPanel($("kpanel"), {
  body: () => body(),
  setK: (k) => {
    setK(k);
    refresh();
  },
  error: (m) => showError(m),
  idle: () => idle(),
});

// ---- settings ------------------------------------------------------------------------------

function kFromSlider(t) {
  return Math.exp(Math.log(K_MIN) + (t / 1000) * (Math.log(K_MAX) - Math.log(K_MIN)));
}

function sliderFromK(k) {
  const c = Math.min(K_MAX, Math.max(K_MIN, k));
  return Math.round(((Math.log(c) - Math.log(K_MIN)) / (Math.log(K_MAX) - Math.log(K_MIN))) * 1000);
}

function setK(k) {
  const v = Number(Number(k).toPrecision(4));
  ui.kValue.value = String(v);
  ui.k.value = String(sliderFromK(v));
}

function plane() {
  const p = planeOf(state.dim, { plane: ui.slicePlane.value, offset: ui.sliceOffset.value });
  if (p.normal !== null) $("slice-axis").textContent = `at ${"xyz"[p.normal]} =`;
  return p;
}

function sliceString() {
  if (state.dim !== 3) return null;
  const p = plane();
  const at = [0, 0, 0];
  at[p.normal] = p.offset;
  return `${ui.slicePlane.value}@${at.join(",")}`;
}

/** The settings as the controls hold them. */
function settings() {
  const eta = ui.eta.value.trim();
  return {
    field: ui.field.value,
    outer_barrier: ui.outer.checked,
    k: Number(ui.kValue.value),
    eta: eta === "" ? null : Number(eta),
    res: Number(ui.res.value),
    layers: Object.fromEntries(LAYERS.map((l) => [l, ui.layer[l].checked])),
    slice: sliceString(),
  };
}

/** The world with the current settings as its [run], so that exports carry them. */
function requestWorld() {
  const s = settings();
  const w = JSON.parse(JSON.stringify(state.world));
  const run = { ...(w.run || {}), field: s.field, k: s.k, outer_barrier: s.outer_barrier };
  if (s.eta !== null) run.eta = s.eta;
  else delete run.eta;
  w.run = run;
  return w;
}

/** The fields every compute request carries. */
function body() {
  const s = settings();
  const b = { world: requestWorld(), field: s.field, outer_barrier: s.outer_barrier, k: s.k };
  if (s.eta !== null) b.eta = s.eta;
  if (s.slice) b.slice = s.slice;
  return b;
}

// ---- state line, errors --------------------------------------------------------------------

function setState(s) {
  document.body.dataset.state = s;
  if (s === "ready") explorer.mark("ready");
}

function showError(m) {
  ui.error.textContent = m;
  ui.error.hidden = !m;
}

function status(text) {
  ui.status.textContent = text;
}

let idleText = "";
/** Puts back the line for the view once side work (a scan, an export) ends. */
function idle() {
  if (document.body.dataset.state !== "busy") status(idleText);
}

watchProgress((short, p) => {
  state.progress.set(short, p);
  showProgress();
});

function showProgress() {
  const parts = [];
  for (const n of ["check", "basin", "field", "equilibria", "trajectory", "continue", "export"]) {
    const L = n === "continue" ? kpanel.channel : layer[n].channel;
    if (!L.busy) continue;
    const p = state.progress.get(n);
    let text = n === "continue" ? "k scan" : n;
    if (layer[n] && layer[n].what) text = layer[n].what;
    if (p && p.busy && p.running === false) text += " (queued)";
    else if (p && p.busy && p.total > 0) text += ` ${Math.round((100 * p.done) / p.total)}% (${p.seconds.toFixed(1)} s)`;
    else if (p && p.busy && p.seconds !== undefined) text += ` (${p.seconds.toFixed(1)} s)`;
    parts.push(text);
  }
  if (parts.length) status("computing: " + parts.join(" \u00b7 "));
}

// ---- drawing -------------------------------------------------------------------------------

function loadImage(src) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error("the server's raster did not decode"));
    img.src = src;
  });
}

function gridBox(grid) {
  if (!grid) return null;
  if (Array.isArray(grid.box)) return grid.box;
  if (grid.xmin !== undefined) return [grid.xmin, grid.xmax, grid.ymin, grid.ymax];
  return null;
}

function workspaceBox() {
  const p = plane();
  const c = toPlane(state.world.workspace.center, p);
  const r = state.world.workspace.radius;
  return [c[0] - r, c[0] + r, c[1] - r, c[1] + r];
}

function worldKey() {
  return JSON.stringify(state.world);
}

function redraw() {
  if (!state.world) return;
  const p = plane();
  view.setBox(workspaceBox());
  const s = settings();
  const images = [];
  const basin = layer.basin.data;
  if (s.layers.basin && basin) images.push({ img: basin.img, box: basin.box });
  const field = layer.field.data;
  if (s.layers.field && field) images.push({ img: field.img, box: field.box, alpha: s.layers.basin && basin ? 0.55 : 1 });
  const drawnWorld = images.length ? (s.layers.basin && basin ? basin.world : field.world) : null;
  const paths = [];
  const ends = [];
  const traj = layer.trajectory.data;
  if (s.layers.trajectory && traj) {
    for (const path of traj.paths) paths.push(path.map((x) => toPlane(x, p)));
    if (traj.start) ends.push({ kind: "start", at: toPlane(traj.start, p) });
    traj.results.forEach((r, i) => {
      const path = traj.paths[i] || [];
      const last = r.position || path[path.length - 1];
      if (!last) return;
      const kind = r.outcome === "converged" ? "reached" : r.outcome === "obstacle" || r.outcome === "boundary" ? "collision" : "stalled";
      ends.push({ kind, at: toPlane(last, p) });
    });
  }
  const note = $("field-note");
  const range = field && field.record && field.record.log10_g_range;
  note.hidden = !(s.layers.field && range);
  if (range) note.textContent = `field picture: streaks along the field, coloured by log10 |g| from ${range[0].toFixed(1)} (dark) to ${range[1].toFixed(1)} (yellow)`;
  const eqs = s.layers.equilibria && layer.equilibria.data ? layer.equilibria.data : [];
  showMarkers(eqs.filter((e) => !offPlane(e, p)));
  view.draw({
    workspace: { c: toPlane(state.world.workspace.center, p), r: state.world.workspace.radius },
    sections: state.world.obstacles.map((o) => section(o, p)),
    staleShapes: drawnWorld !== null && drawnWorld !== worldKey(),
    target: toPlane(state.world.potential.target, p),
    images,
    // as the figures: in a 3-D slice only the equilibria in its plane
    equilibria: eqs.filter((e) => !offPlane(e, p)).map((e) => ({ kind: e.kind, at: toPlane(e.position, p) })),
    paths,
    ends,
    selected: editor.selected,
    handles: editor.handles(),
    axisNames: ["x", "y", "z"].filter((_, i) => p.axes.includes(i)),
  });
}

const MARKER_NAMES = {
  target: "target",
  minimum: "stable spurious equilibrium",
  saddle: "saddle",
  source: "unstable equilibrium",
  degenerate: "degenerate",
};

/** The markers' key, with counts of those drawn. */
function showMarkers(drawn) {
  const ul = $("markers");
  const counts = new Map([["target", 1]]);
  for (const e of drawn) counts.set(e.kind, (counts.get(e.kind) || 0) + 1);
  const sig = JSON.stringify([...counts]);
  if (ul.dataset.sig === sig) return;
  ul.dataset.sig = sig;
  ul.textContent = "";
  for (const [kind, n] of counts) {
    const li = document.createElement("li");
    const c = document.createElement("canvas");
    const dpr = window.devicePixelRatio || 1;
    c.width = 16 * dpr;
    c.height = 16 * dpr;
    const v = Object.create(View.prototype);
    v.ctx = c.getContext("2d");
    v.ctx.scale(dpr, dpr);
    v.marker(kind, [8, 8]);
    const t = document.createElement("span");
    t.textContent = kind === "target" ? "target" : `${MARKER_NAMES[kind]} (${n})`;
    li.append(c, t);
    ul.appendChild(li);
  }
}

function offPlane(e, p) {
  return p.dim === 3 && Math.abs(e.position[p.normal] - p.offset) > 1e-6 * state.world.workspace.radius;
}

function rgb(c) {
  return c ? `rgb(${c[0]},${c[1]},${c[2]})` : "#999";
}

function pct(f) {
  if (!(f > 0)) return "0%";
  const v = 100 * f;
  return v < 0.1 ? "<0.1%" : v < 10 ? `${v.toFixed(1)}%` : `${v.toFixed(0)}%`;
}

function showLegend(summary, full) {
  const pal = state.palette || {};
  const ul = ui.legend;
  ul.textContent = "";
  const item = (colour, label, share, marker) => {
    const li = document.createElement("li");
    const sw = document.createElement("span");
    sw.className = "sw";
    sw.style.background = colour;
    if (marker) sw.style.borderRadius = "50%";
    const t = document.createElement("span");
    t.textContent = label;
    const v = document.createElement("span");
    v.className = "share";
    v.textContent = share;
    li.append(sw, t, v);
    ul.appendChild(li);
  };
  const fr = summary.fractions || {};
  const atts = summary.attractors || [];
  const ramp = pal.target_ramp || [];
  const tf = summary.target_fraction !== undefined ? summary.target_fraction : fr.converged;
  item(rgb(ramp[Math.floor(ramp.length * 0.55)]), "target's basin", pct(tf));
  let inAttractors = 0;
  for (const a of atts) {
    const c = (pal.attractors || [])[a.id - 1] || pal.other_attractors;
    const at = (a.position || []).map((v) => (Math.abs(v) < 5e-3 ? "0" : v.toFixed(2)).replace("-", "\u2212")).join(", ");
    item(rgb(c), `min ${a.id} (${at}) ${a.type || ""}`, pct(a.fraction));
    inAttractors += a.fraction || 0;
  }
  for (const o of ["obstacle", "boundary", "step-limit"]) {
    if (fr[o] > 0) item(rgb((pal.outcomes || {})[o]), o === "step-limit" ? "still moving at the step limit" : `into ${o === "obstacle" ? "an obstacle" : "the boundary"}`, pct(fr[o]));
  }
  const loose = (fr.stalled || 0) - inAttractors;
  if (loose > 1e-4) item(rgb((pal.outcomes || {}).stalled), "stalled in no basin (saddles)", pct(loose));
  const g = summary.grid || {};
  const res = g.resolution ? g.resolution.join("\u00d7") : g.width ? `${g.width}\u00d7${g.height}` : "";
  const li = document.createElement("li");
  li.className = "note";
  const secs = summary.wall_seconds !== undefined ? `, ${Number(summary.wall_seconds).toFixed(2)} s` : "";
  li.textContent = `${summary.field || ""} field, k = ${fmtNum(summary.k ?? settings().k, 4)}, ${res} px${full ? "" : " (coarse)"}${secs}; shares of free pixels`;
  ul.appendChild(li);
}

function showSelection() {
  const w = state.world;
  document.querySelector("[data-role=remove-obstacle]").disabled = editor.selected === null;
  if (!w || editor.selected === null || !w.obstacles[editor.selected]) {
    ui.selection.textContent = "click an obstacle to edit it";
    return;
  }
  const o = w.obstacles[editor.selected];
  const lines = [`obstacle ${editor.selected}: centre (${o.center.map((v) => fmtNum(v, 4)).join(", ")})`];
  if (o.semi_axes) lines.push(`semi-axes ${o.semi_axes.map((v) => fmtNum(v, 4)).join(", ")}`);
  if (o.rotation_deg !== undefined) lines.push(`rotation ${fmtNum(o.rotation_deg, 4)}\u00b0`);
  const cond = state.valid && state.valid.conditions && state.valid.conditions.find((c) => c.obstacle === editor.selected);
  if (cond && worldKey() === state.validKey) lines.push(`paper's condition ${cond.holds ? "holds" : "fails"}`);
  ui.selection.textContent = lines.join("\n");
}

// ---- the layers ----------------------------------------------------------------------------

/** Runs `work` for a layer unless what it would draw (key) is drawn or being computed. */
async function runLayer(name, key, work) {
  const L = layer[name];
  if (L.key === key) return;
  if (L.pending && L.pending.key === key) return L.pending.promise;
  L.channel.abort();
  const current = () => L.pending !== null && L.pending.key === key;
  const promise = work(current).then(() => {
    if (current()) L.key = key;
  });
  L.pending = { key, promise };
  try {
    await promise;
  } finally {
    if (L.pending && L.pending.promise === promise) L.pending = null;
  }
}

function dropLayer(name) {
  const L = layer[name];
  L.channel.abort();
  L.pending = null;
}

async function showBasin(r, req, full, wkey) {
  const img = await loadImage(r.raster);
  const box = gridBox(r.grid) || workspaceBox();
  layer.basin.data = { img, box, summary: r, request: req, full, world: wkey };
  if (!full) layer.basin.key = null; // a coarse map or a preview: the refined one is not drawn
  const m = ui.map;
  m.width = img.naturalWidth;
  m.height = img.naturalHeight;
  const ctx = m.getContext("2d", { willReadFrequently: true });
  ctx.imageSmoothingEnabled = false;
  ctx.clearRect(0, 0, m.width, m.height);
  ctx.drawImage(img, 0, 0);
  const replay = { ...req };
  delete replay.raster;
  explorer.lastBasinRequest = replay;
  showLegend(r, full);
  redraw();
  explorer.mark(full ? "refined" : "map", { res: img.naturalWidth, server_s: r.wall_seconds });
}

/**
 * The basin map: a coarse exact map first, then the refined one at the chosen resolution.
 * `gate()` is called once the refined map is asked for (or is drawn or on its way already),
 * so that the other layers queue behind it on the server's one view lane.
 */
function basinLayer(b, s, gate) {
  const wkey = worldKey();
  const fine = { ...b, res: s.res, refine: true, raster: true };
  const key = JSON.stringify(fine);
  const L = layer.basin;
  if (L.key === key || (L.pending && L.pending.key === key)) gate();
  return runLayer("basin", key, async (current) => {
    const ch = layer.basin.channel;
    const coarseRes = explorer.coarseRes;
    if (s.res > coarseRes) {
      const coarse = { ...b, res: coarseRes, raster: true };
      layer.basin.what = `basin ${coarseRes}\u00b2`;
      const r = await ch.post("/api/basin", coarse);
      if (!current()) throw new Cancelled("basin");
      await showBasin(r, coarse, false, wkey);
    }
    layer.basin.what = `basin ${s.res}\u00b2 refined`;
    const asked = ch.post("/api/basin", fine);
    gate();
    const r = await asked;
    if (!current()) throw new Cancelled("basin");
    await showBasin(r, fine, true, wkey);
  });
}

function fieldLayer(b, s) {
  const wkey = worldKey();
  const req = { ...b, res: s.res, raster: true };
  return runLayer("field", JSON.stringify(req), async (current) => {
    layer.field.what = `field ${s.res}\u00b2`;
    const r = await layer.field.channel.post("/api/field", req);
    if (!current()) throw new Cancelled("field");
    const img = await loadImage(r.raster);
    layer.field.data = { img, box: gridBox(r.grid) || workspaceBox(), record: r, world: wkey };
    redraw();
  });
}

function kindOf(e) {
  const t = String(e.type || "");
  if (t.includes("saddle")) return "saddle";
  if (t.includes("degenerate")) return "degenerate";
  if (e.unstable === 0 || t.startsWith("stable")) return "minimum";
  return "source";
}

function equilibriaLayer(b) {
  return runLayer("equilibria", JSON.stringify(b), async (current) => {
    const r = await layer.equilibria.channel.post("/api/equilibria", b);
    if (!current()) throw new Cancelled("equilibria");
    layer.equilibria.data = (r.equilibria || []).filter((e) => !e.target).map((e) => ({ kind: kindOf(e), position: e.position, type: e.type }));
    layer.equilibria.counts = r.counts;
    redraw();
  });
}

function trajectoryLayer(b) {
  if (!state.start) return Promise.resolve();
  const req = { ...b, start: state.start };
  return runLayer("trajectory", JSON.stringify(req), async (current) => {
    const r = await layer.trajectory.channel.post("/api/trajectory", req);
    if (!current()) throw new Cancelled("trajectory");
    layer.trajectory.data = { paths: r.paths || [], results: r.results || [], start: req.start };
    const res = (r.results || [])[0];
    ui.trajInfo.textContent = res
      ? `trajectory from (${req.start.map((v) => fmtNum(v, 3)).join(", ")}): ${res.outcome} after ${res.steps} steps` + (res.obstacle !== null && res.obstacle !== undefined ? ` (obstacle ${res.obstacle})` : "")
      : "";
    redraw();
  });
}

// ---- refreshing ----------------------------------------------------------------------------

function fail(gen, message) {
  if (gen !== state.gen) return;
  showError(message);
  setState("error");
  idleText = "error: the view shows the last map that could be drawn";
  status(idleText);
}

/** Brings every enabled layer up to the current world and settings. */
async function refresh() {
  if (!state.world) return;
  const gen = ++state.gen;
  if (state.drag.inFlight) layer.basin.channel.abort(); // the preview: the basin layer asks again
  state.drag.again = false;
  setState("busy");
  const s = settings();
  const b = body();
  const wkey = worldKey();
  // The server runs the view's jobs one at a time. The basin map is asked for at once, beside
  // the check (it ends the drag preview's job on the server, being on its channel, and an
  // invalid world is refused by both); the other layers queue behind the refined map.
  let gate;
  const opened = new Promise((resolve) => (gate = resolve));
  let basinTask = null;
  for (const n of LAYERS) if (!s.layers[n]) dropLayer(n);
  if (s.layers.basin) {
    basinTask = basinLayer(b, s, gate).finally(gate);
    basinTask.catch(() => {}); // settled below, or dropped with an invalid world
  } else gate();
  let chk;
  layer.check.what = "checking the world";
  try {
    chk = await layer.check.channel.post("/api/check", { world: b.world });
  } catch (e) {
    if (e instanceof Cancelled || gen !== state.gen) return;
    for (const n of LAYERS) dropLayer(n);
    return fail(gen, e.message);
  }
  if (gen !== state.gen) return;
  if (chk.valid === false) {
    for (const n of LAYERS) dropLayer(n);
    return fail(gen, chk.error || "the world is not valid");
  }
  state.valid = chk;
  state.validKey = wkey;
  showError("");
  showSelection();
  updateShare(chk.toml, s);
  const tasks = basinTask ? [basinTask] : [];
  const after = (f) => opened.then(() => (gen === state.gen ? f() : undefined));
  if (s.layers.equilibria) tasks.push(after(() => equilibriaLayer(b)));
  if (s.layers.trajectory) tasks.push(after(() => trajectoryLayer(b)));
  if (s.layers.field) tasks.push(after(() => fieldLayer(b, s)));
  showProgress();
  redraw();
  const results = await Promise.allSettled(tasks);
  if (gen !== state.gen) return;
  const errors = results.filter((r) => r.status === "rejected" && !(r.reason instanceof Cancelled)).map((r) => r.reason.message);
  if (errors.length) return fail(gen, errors.join("\n"));
  if (results.some((r) => r.status === "rejected")) return; // replaced by work not yet counted
  setState("ready");
  const d = layer.basin.data;
  const bits = [];
  if (s.layers.basin && d) bits.push(`basin ${(d.summary.grid && d.summary.grid.resolution ? d.summary.grid.resolution : [d.img.naturalWidth, d.img.naturalHeight]).join("\u00d7")} in ${Number(d.summary.wall_seconds || 0).toFixed(2)} s`);
  if (s.layers.equilibria && layer.equilibria.data) {
    const off = layer.equilibria.data.filter((e) => offPlane(e, plane())).length;
    bits.push(`${layer.equilibria.data.length + 1} equilibria` + (off ? ` (${off} off this plane, not drawn)` : ""));
  }
  if (s.layers.field && layer.field.data) bits.push("field drawn");
  idleText = "ready" + (bits.length ? ": " + bits.join(", ") : "");
  status(idleText);
}

/** While dragging: one coarse map at a time, for the geometry as it is when it starts. */
async function dragPreview() {
  if (state.drag.inFlight) {
    state.drag.again = true;
    return;
  }
  state.drag.inFlight = true;
  state.drag.again = false;
  const gen = ++state.gen;
  setState("busy");
  const b = body();
  const wkey = worldKey();
  const req = { ...b, res: Math.min(explorer.coarseRes, settings().res), raster: true };
  layer.basin.what = "basin (dragging)";
  // The preview goes on the basin layer's channel, so that the map asked for at pointerup
  // ends it on the server too (not only its fetch).
  dropLayer("basin");
  try {
    const r = await layer.basin.channel.post("/api/basin", req);
    if (gen === state.gen && editor.drag && settings().layers.basin) {
      showError("");
      await showBasin(r, req, false, wkey);
    }
  } catch (e) {
    if (!(e instanceof Cancelled) && gen === state.gen) showError(e.message);
  } finally {
    state.drag.inFlight = false;
  }
  if (state.drag.again && editor.drag) dragPreview();
}

function edited(final) {
  showSelection();
  redraw();
  if (final) {
    explorer.mark("edit");
    refresh();
  } else if (settings().layers.basin) dragPreview();
}

function pick(p) {
  const pl = plane();
  const x = new Array(state.dim).fill(0);
  x[pl.axes[0]] = p[0];
  x[pl.axes[1]] = p[1];
  if (pl.normal !== null) x[pl.normal] = pl.offset;
  state.start = x.map((v) => Math.round(v * 1e4) / 1e4);
  if (!ui.layer.trajectory.checked) ui.layer.trajectory.checked = true;
  refresh();
}

let debounceTimer = null;
function soon(ms = 80) {
  clearTimeout(debounceTimer);
  debounceTimer = setTimeout(refresh, ms);
}

function updateShare(toml, s) {
  const frag = encodeFragment(toml, s);
  const url = location.origin + location.pathname + frag;
  ui.share.value = url;
  try {
    history.replaceState(null, "", frag);
  } catch {
    // a page opened from a file cannot rewrite its URL
  }
}

// ---- adding obstacles ----------------------------------------------------------------------

function addObstacle() {
  const w = state.world;
  const p = plane();
  const R = w.workspace.radius;
  const rho = R * 0.08;
  const c0 = toPlane(w.workspace.center, p);
  const t = toPlane(w.potential.target, p);
  const outlines = w.obstacles
    .map((o) => section(o, p))
    .filter(Boolean)
    .map((s) => Array.from({ length: 48 }, (_, j) => {
      const a = (2 * Math.PI * j) / 48;
      return [s.c[0] + Math.cos(a) * s.e1[0] + Math.sin(a) * s.e2[0], s.c[1] + Math.cos(a) * s.e1[1] + Math.sin(a) * s.e2[1]];
    }));
  let best = null;
  for (let i = 0; i < 600; i++) {
    const ang = i * 2.399963,
      rad = R * 0.92 * Math.sqrt((i + 0.5) / 600);
    const q = [c0[0] + rad * Math.cos(ang), c0[1] + rad * Math.sin(ang)];
    let clear = R - Math.hypot(q[0] - c0[0], q[1] - c0[1]);
    clear = Math.min(clear, Math.hypot(q[0] - t[0], q[1] - t[1]) - 0.05 * R);
    for (const pts of outlines) for (const v of pts) clear = Math.min(clear, Math.hypot(q[0] - v[0], q[1] - v[1]));
    const inside = w.obstacles.some((o) => {
      const s = section(o, p);
      return s && Math.hypot(q[0] - s.c[0], q[1] - s.c[1]) < Math.hypot(...s.e1);
    });
    if (!inside && (best === null || clear > best.clear)) best = { q, clear };
  }
  if (!best || best.clear < rho * 1.2) {
    showError("no room for another obstacle: move or shrink one first");
    return;
  }
  const ob = { center: new Array(state.dim).fill(0), semi_axes: [rho, rho * 0.5] };
  ob.center[p.axes[0]] = Math.round(best.q[0] * 100) / 100;
  ob.center[p.axes[1]] = Math.round(best.q[1] * 100) / 100;
  if (state.dim === 3) {
    ob.center[p.normal] = p.offset;
    ob.semi_axes.push(rho * 0.5);
    ob.rotation = [
      [1, 0, 0],
      [0, 1, 0],
      [0, 0, 1],
    ];
  } else ob.rotation_deg = 0;
  ob.semi_axes = ob.semi_axes.map((v) => Math.round(v * 1000) / 1000);
  w.obstacles.push(ob);
  editor.selected = w.obstacles.length - 1;
  edited(true);
}

// ---- exports -------------------------------------------------------------------------------

function fileStem() {
  return (state.world && state.world.name ? state.world.name : "world").replace(/[^A-Za-z0-9._-]+/g, "-");
}

async function exportFigure(format) {
  const kind = document.querySelector("[data-role=export-figure]").value;
  const s = settings();
  const b = { ...body(), format };
  let path = "/api/basin";
  if (kind === "basin") Object.assign(b, { res: s.res, refine: true });
  else if (kind === "field") Object.assign(b, { res: s.res }), (path = "/api/field");
  else path = "/api/equilibria";
  layer.export.what = `${kind} figure (${format})`;
  showProgress();
  try {
    const blob = await layer.export.channel.post(path, b, "blob");
    download(`${fileStem()}-${kind}.${format}`, blob);
    idle();
  } catch (e) {
    idle();
    if (!(e instanceof Cancelled)) showError(`export: ${e.message}`);
  }
}

function wire() {
  const now = () => refresh();
  ui.field.addEventListener("change", () => {
    kpanel.stale();
    now();
  });
  ui.outer.addEventListener("change", () => {
    kpanel.stale();
    now();
  });
  ui.k.addEventListener("input", () => {
    setK(kFromSlider(Number(ui.k.value)));
    soon(60);
  });
  ui.k.addEventListener("change", now);
  ui.kValue.addEventListener("input", () => {
    const k = Number(ui.kValue.value);
    if (ui.kValue.value.trim() === "" || !Number.isFinite(k)) return;
    ui.k.value = String(sliderFromK(k));
    soon(explorer.kDebounceMs);
  });
  ui.kValue.addEventListener("change", () => {
    if (Number.isFinite(Number(ui.kValue.value)) && ui.kValue.value.trim() !== "") now();
  });
  ui.eta.addEventListener("input", () => soon(150));
  ui.res.addEventListener("change", now);
  for (const l of LAYERS) ui.layer[l].addEventListener("change", () => {
    redraw();
    now();
  });
  ui.radius.addEventListener("input", () => {
    const r = Number(ui.radius.value);
    if (!(r > 0)) return;
    state.world.workspace.radius = r;
    kpanel.stale();
    redraw();
    soon(150);
  });
  ui.slicePlane.addEventListener("change", () => {
    redraw();
    now();
  });
  ui.sliceOffset.addEventListener("input", () => {
    redraw();
    soon(120);
  });
  $("add-obstacle").addEventListener("click", addObstacle);
  $("remove-obstacle").addEventListener("click", () => {
    if (editor.selected === null) return;
    state.world.obstacles.splice(editor.selected, 1);
    editor.selected = null;
    edited(true);
  });
  $("export-toml").addEventListener("click", () => {
    if (state.valid) download(`${fileStem()}.toml`, state.valid.toml, "application/toml");
  });
  $("export-json").addEventListener("click", () => {
    const d = layer.basin.data;
    if (!d) return showError("no basin map yet to export");
    const j = { ...d.summary };
    delete j.raster;
    download(`${fileStem()}-basin.json`, JSON.stringify(j, null, 2), "application/json");
  });
  for (const f of ["png", "svg", "pdf"]) $(`export-${f}`).addEventListener("click", () => exportFigure(f));
  $("copy-share").addEventListener("click", async () => {
    try {
      await navigator.clipboard.writeText(ui.share.value);
      status("link copied");
    } catch {
      ui.share.select();
      document.execCommand("copy");
    }
  });
  let resizeTimer = null;
  window.addEventListener("resize", () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => {
      view.resize();
      redraw();
    }, 50);
  });
  window.addEventListener("error", (e) => showError(`page error: ${e.message}`));
  window.addEventListener("unhandledrejection", (e) => {
    if (!(e.reason instanceof Cancelled)) showError(`page error: ${e.reason && e.reason.message ? e.reason.message : e.reason}`);
  });
}

function applySettings(frag, run) {
  ui.field.value = frag.field || (run && run.field) || "navigation";
  ui.outer.checked = frag.outer_barrier ?? (run && run.outer_barrier) ?? true;
  setK(frag.k ?? (run && run.k) ?? 10);
  const eta = frag.eta ?? (run && run.eta);
  ui.eta.value = eta === undefined || eta === null ? "" : String(eta);
  if (frag.res) {
    const r = String(Math.round(frag.res));
    if (![...ui.res.options].some((o) => o.value === r)) ui.res.add(new Option(r, r));
    ui.res.value = r;
  }
  if (frag.layers) for (const l of LAYERS) ui.layer[l].checked = frag.layers.includes(l);
  if (state.dim === 3) {
    ui.sliceBox.hidden = false;
    const t = state.world.potential.target;
    let planeName = "xy",
      at = [t[0], t[1], t[2]];
    const m = frag.slice && frag.slice.match(/^(xy|xz|yz)(?:@([-+0-9.eE]+),([-+0-9.eE]+),([-+0-9.eE]+))?$/);
    if (m) {
      planeName = m[1];
      if (m[2] !== undefined) at = [Number(m[2]), Number(m[3]), Number(m[4])];
    }
    ui.slicePlane.value = planeName;
    const pl = planeOf(3, { plane: planeName, offset: 0 });
    ui.sliceOffset.value = String(at[pl.normal]);
  }
  ui.radius.value = String(state.world.workspace.radius);
}

async function init() {
  wire();
  status("loading");
  let start;
  try {
    start = await getJson("/api/start");
  } catch (e) {
    showError(`cannot start: ${e.message}`);
    setState("error");
    status("error");
    return;
  }
  state.palette = start.palette || null;
  state.limits = start.limits || {};
  $("backend").textContent = [start.source, start.backend].filter(Boolean).join(" \u00b7 ");
  const frag = decodeFragment(location.hash);
  let chk = null;
  const notes = [];
  for (const toml of frag.toml ? [frag.toml, start.toml] : [start.toml]) {
    try {
      chk = await layer.check.channel.post("/api/check", { world: toml });
      if (chk.valid !== false) break;
      notes.push(chk.error || "invalid world");
      chk = null;
    } catch (e) {
      notes.push(frag.toml && toml === frag.toml ? `the link's world: ${e.message}; showing the starting world` : e.message);
    }
  }
  if (!chk) {
    showError(notes.join("\n"));
    setState("error");
    status("error");
    return;
  }
  state.world = chk.world;
  state.dim = chk.dim || chk.world.workspace.center.length;
  state.valid = chk;
  state.validKey = worldKey();
  $("world-name").textContent = chk.name || chk.world.name || "";
  applySettings(frag, chk.world.run);
  view.resize();
  redraw();
  await refresh();
  if (notes.length) showError(notes.join("\n"));
}

explorer.state = () => ({ settings: settings(), world: state.world ? JSON.parse(JSON.stringify(state.world)) : null, toml: state.valid ? state.valid.toml : null, selected: editor.selected, start: state.start });
explorer.worldToClient = (u, v) => {
  const r = view.canvas.getBoundingClientRect();
  const [x, y] = view.toPx([u, v]);
  return [r.left + x, r.top + y];
};
explorer.setK = (k) => {
  setK(k);
  refresh();
};
explorer.refresh = refresh;

init();
