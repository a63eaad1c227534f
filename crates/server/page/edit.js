// Editing the world on the map: click selects an obstacle; drag its centre, the handles at the
// ends of its semi-axes, or the round rotation handle; drag the target marker. Keys: arrows
// move the selection (shift: bigger steps), [ and ] rotate, + and - scale, Delete removes,
// Escape deselects. A click on free space (with the trajectory layer on) or a shift-click
// picks a trajectory start.

import { section, insideSection } from "./view.js";

const HIT_PX = 9;

export class Editor {
  /**
   * host: { view, world(), plane(), onEdit(final: bool), onPick(planePoint), onSelect(),
   *         trajectoryOn() }
   */
  constructor(host) {
    this.host = host;
    this.selected = null;
    this.drag = null;
    const c = host.view.canvas;
    c.addEventListener("pointerdown", (e) => this.down(e));
    c.addEventListener("pointermove", (e) => this.move(e));
    c.addEventListener("pointerup", (e) => this.up(e));
    c.addEventListener("pointercancel", (e) => this.up(e));
    document.addEventListener("keydown", (e) => this.key(e));
  }

  point(e) {
    const r = this.host.view.canvas.getBoundingClientRect();
    return this.host.view.toWorld(e.clientX - r.left, e.clientY - r.top);
  }

  pxDist(p, q) {
    const s = this.host.view.scale;
    return Math.hypot(p[0] - q[0], p[1] - q[1]) * s;
  }

  /** The handles of the selection, in plane coordinates. */
  handles() {
    const w = this.host.world();
    if (this.selected === null || !w || !w.obstacles[this.selected]) return [];
    const plane = this.host.plane();
    const s = section(w.obstacles[this.selected], plane);
    if (!s) return [];
    const hs = [{ kind: "move", at: s.c }];
    if (plane.dim === 2 && w.obstacles[this.selected].semi_axes) {
      const len = Math.hypot(...s.e1);
      const extra = 22 / this.host.view.scale;
      const f = (len + extra) / len;
      hs.push({ kind: "axis0", at: [s.c[0] + s.e1[0], s.c[1] + s.e1[1]], from: s.c });
      hs.push({ kind: "axis1", at: [s.c[0] + s.e2[0], s.c[1] + s.e2[1]], from: s.c });
      hs.push({ kind: "rotate", at: [s.c[0] + f * s.e1[0], s.c[1] + f * s.e1[1]], from: [s.c[0] + s.e1[0], s.c[1] + s.e1[1]] });
    }
    return hs;
  }

  /** What lies under plane point p: a handle, the target, an obstacle, or nothing. */
  hit(p) {
    // the nearest of the selection's handles (its centre one of them, so that a thin
    // obstacle's centre still moves it rather than stretching it)
    let best = null;
    for (const h of this.handles()) {
      const d = this.pxDist(h.at, p);
      if (d <= HIT_PX && (best === null || d < best.d)) best = { d, kind: h.kind };
    }
    if (best && best.kind !== "move") return { kind: best.kind };
    if (best) return { kind: "move", index: this.selected };
    const w = this.host.world();
    if (!w) return null;
    const plane = this.host.plane();
    const t = w.potential.target;
    if (this.pxDist([t[plane.axes[0]], t[plane.axes[1]]], p) <= HIT_PX) return { kind: "target" };
    for (let i = w.obstacles.length - 1; i >= 0; i--) {
      const s = section(w.obstacles[i], plane);
      if (s && (insideSection(s, p) || this.pxDist(s.c, p) <= HIT_PX)) return { kind: "move", index: i };
    }
    return null;
  }

  down(e) {
    if (e.button !== 0) return;
    const p = this.point(e);
    const h = e.shiftKey ? null : this.hit(p);
    if (!h) {
      this.selected = null;
      this.host.onSelect();
      if (e.shiftKey || this.host.trajectoryOn()) this.host.onPick(p);
      return;
    }
    e.preventDefault();
    this.host.view.canvas.focus({ preventScroll: true });
    this.host.view.canvas.setPointerCapture(e.pointerId);
    const w = this.host.world();
    const plane = this.host.plane();
    if (h.kind === "move" && h.index !== undefined) {
      this.selected = h.index;
      this.host.onSelect();
    }
    const ob = this.selected !== null ? w.obstacles[this.selected] : null;
    const c = h.kind === "target" ? w.potential.target : ob.center;
    this.drag = { kind: h.kind, grab: [p[0] - c[plane.axes[0]], p[1] - c[plane.axes[1]]], moved: false };
  }

  move(e) {
    const canvas = this.host.view.canvas;
    if (!this.drag) {
      const h = this.hit(this.point(e));
      canvas.style.cursor = !h ? "crosshair" : h.kind === "rotate" ? "grab" : h.kind.startsWith("axis") ? "ew-resize" : "move";
      return;
    }
    const p = this.point(e);
    const w = this.host.world();
    const plane = this.host.plane();
    const [a, b] = plane.axes;
    const d = this.drag;
    if (d.kind === "target") {
      w.potential.target[a] = round(p[0] - d.grab[0]);
      w.potential.target[b] = round(p[1] - d.grab[1]);
    } else {
      const ob = w.obstacles[this.selected];
      if (d.kind === "move") {
        ob.center[a] = round(p[0] - d.grab[0]);
        ob.center[b] = round(p[1] - d.grab[1]);
      } else {
        const q = [p[0] - ob.center[0], p[1] - ob.center[1]];
        const t = ((ob.rotation_deg || 0) * Math.PI) / 180;
        if (d.kind === "axis0") ob.semi_axes[0] = round(Math.max(0.05, q[0] * Math.cos(t) + q[1] * Math.sin(t)));
        else if (d.kind === "axis1") ob.semi_axes[1] = round(Math.max(0.05, -q[0] * Math.sin(t) + q[1] * Math.cos(t)));
        else if (d.kind === "rotate") ob.rotation_deg = round(normDeg((Math.atan2(q[1], q[0]) * 180) / Math.PI), 1);
      }
    }
    d.moved = true;
    this.host.onEdit(false);
  }

  up(e) {
    if (!this.drag) return;
    const moved = this.drag.moved;
    this.drag = null;
    try {
      this.host.view.canvas.releasePointerCapture(e.pointerId);
    } catch {
      // not captured
    }
    if (moved) this.host.onEdit(true);
    else this.host.onSelect();
  }

  key(e) {
    const tag = (e.target && e.target.tagName) || "";
    if (["INPUT", "SELECT", "TEXTAREA", "BUTTON"].includes(tag) && e.target.type !== "checkbox") return;
    if (e.key === "Escape") {
      this.selected = null;
      this.host.onSelect();
      return;
    }
    const w = this.host.world();
    if (this.selected === null || !w || !w.obstacles[this.selected]) return;
    const ob = w.obstacles[this.selected];
    const plane = this.host.plane();
    const [a, b] = plane.axes;
    const r = w.workspace.radius;
    const step = e.shiftKey ? r / 10 : r / 100;
    let handled = true;
    switch (e.key) {
      case "ArrowLeft":
        ob.center[a] = round(ob.center[a] - step);
        break;
      case "ArrowRight":
        ob.center[a] = round(ob.center[a] + step);
        break;
      case "ArrowUp":
        ob.center[b] = round(ob.center[b] + step);
        break;
      case "ArrowDown":
        ob.center[b] = round(ob.center[b] - step);
        break;
      case "[":
      case "]":
      case "{":
      case "}":
        if (plane.dim !== 2 || !ob.semi_axes) return;
        ob.rotation_deg = round(normDeg((ob.rotation_deg || 0) + (e.key === "[" || e.key === "{" ? 1 : -1) * (e.shiftKey ? 15 : 5)), 1);
        break;
      case "+":
      case "=":
      case "-":
      case "_": {
        if (!ob.semi_axes) return;
        const f = e.key === "+" || e.key === "=" ? (e.shiftKey ? 1.2 : 1.05) : e.shiftKey ? 1 / 1.2 : 1 / 1.05;
        ob.semi_axes = ob.semi_axes.map((s) => round(Math.max(0.05, s * f)));
        break;
      }
      case "Delete":
      case "Backspace":
        w.obstacles.splice(this.selected, 1);
        this.selected = null;
        break;
      default:
        handled = false;
    }
    if (handled) {
      e.preventDefault();
      this.host.onSelect();
      this.host.onEdit(true);
    }
  }
}

function round(v, digits = 4) {
  const f = 10 ** digits;
  return Math.round(v * f) / f;
}

function normDeg(d) {
  let x = ((d + 180) % 360 + 360) % 360 - 180;
  return x;
}
