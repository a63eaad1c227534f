// The map view: world axes with ticks as the figures draw them (white background, a frame,
// outward ticks in world units, square pixels), the basin and field rasters in their grid
// box, obstacle outlines, the target, equilibria, a trajectory, and the selection's handles.
// Also the geometry the editor shares: an obstacle's cut by the view's plane.

const EDGE = "#000";
const OBSTACLE = "rgb(52,56,66)";
const MINIMUM = "rgb(214,0,0)";
const AXIS_NAMES = ["x", "y", "z"];

// ---- geometry ------------------------------------------------------------------------------

/** The view's plane: axes (a, b) of the world, and for 3-D the normal axis and its offset. */
export function planeOf(dim, slice) {
  if (dim !== 3) return { dim: 2, axes: [0, 1], normal: null, offset: 0 };
  const name = slice.plane || "xy";
  const axes = [AXIS_NAMES.indexOf(name[0]), AXIS_NAMES.indexOf(name[1])];
  const normal = [0, 1, 2].find((i) => !axes.includes(i));
  return { dim: 3, axes, normal, offset: Number(slice.offset) || 0 };
}

/** The obstacle's shape matrix S, with (x - c)^T S (x - c) <= 1 inside. */
export function shapeMatrix(o, dim) {
  const S = Array.from({ length: dim }, () => new Array(dim).fill(0));
  if (o.A && o.r) {
    for (let i = 0; i < dim; i++) for (let j = 0; j < dim; j++) S[i][j] = o.A[i][j] / (o.r * o.r);
    return S;
  }
  let rows;
  if (dim === 2) {
    const t = ((o.rotation_deg || 0) * Math.PI) / 180;
    rows = [
      [Math.cos(t), Math.sin(t)],
      [-Math.sin(t), Math.cos(t)],
    ];
  } else {
    rows = o.rotation || [
      [1, 0, 0],
      [0, 1, 0],
      [0, 0, 1],
    ];
  }
  for (let k = 0; k < dim; k++) {
    const w = 1 / (o.semi_axes[k] * o.semi_axes[k]);
    for (let i = 0; i < dim; i++) for (let j = 0; j < dim; j++) S[i][j] += w * rows[k][i] * rows[k][j];
  }
  return S;
}

/**
 * The obstacle's cut by the plane, in plane coordinates: its centre `c` and its two
 * semi-axis vectors `e1`, `e2` (orthogonal); null where the plane misses it.
 */
export function section(o, plane) {
  if (plane.dim === 2) {
    const t = ((o.rotation_deg || 0) * Math.PI) / 180;
    if (o.semi_axes) {
      const [a, b] = o.semi_axes;
      return {
        c: [o.center[0], o.center[1]],
        e1: [a * Math.cos(t), a * Math.sin(t)],
        e2: [-b * Math.sin(t), b * Math.cos(t)],
      };
    }
  }
  const dim = plane.dim;
  const S = shapeMatrix(o, dim);
  const [a, b] = plane.axes;
  const d = new Array(dim).fill(0);
  for (let i = 0; i < dim; i++) d[i] = -o.center[i];
  d[a] = -o.center[a];
  d[b] = -o.center[b];
  if (plane.normal !== null) d[plane.normal] = plane.offset - o.center[plane.normal];
  // (x - c) = d + u e_a + v e_b, with d's in-plane parts measured from u = v = 0.
  const Sd = S.map((row) => row.reduce((s, v, j) => s + v * d[j], 0));
  const N = [
    [S[a][a], S[a][b]],
    [S[b][a], S[b][b]],
  ];
  const m = [Sd[a], Sd[b]];
  const cst = d.reduce((s, v, i) => s + v * Sd[i], 0);
  const det = N[0][0] * N[1][1] - N[0][1] * N[1][0];
  if (!(Math.abs(det) > 0)) return null;
  const c = [-(N[1][1] * m[0] - N[0][1] * m[1]) / det, -(-N[1][0] * m[0] + N[0][0] * m[1]) / det];
  const level = 1 - (cst + c[0] * m[0] + c[1] * m[1]);
  if (!(level > 0)) return null;
  // eigen-decomposition of the symmetric 2x2 shape N / level
  const p = N[0][0] / level,
    q = N[0][1] / level,
    r = N[1][1] / level;
  const mean = (p + r) / 2,
    diff = Math.hypot((p - r) / 2, q);
  const l1 = mean - diff,
    l2 = mean + diff;
  const ang = 0.5 * Math.atan2(2 * q, p - r) + Math.PI / 2; // direction of the smaller eigenvalue
  const v1 = [Math.cos(ang), Math.sin(ang)],
    v2 = [-Math.sin(ang), Math.cos(ang)];
  const s1 = 1 / Math.sqrt(l1),
    s2 = 1 / Math.sqrt(l2);
  return { c, e1: [v1[0] * s1, v1[1] * s1], e2: [v2[0] * s2, v2[1] * s2] };
}

/** Whether plane point p lies in the section s (its quadratic form <= 1). */
export function insideSection(s, p, grow = 1) {
  const d = [p[0] - s.c[0], p[1] - s.c[1]];
  const n1 = s.e1[0] ** 2 + s.e1[1] ** 2,
    n2 = s.e2[0] ** 2 + s.e2[1] ** 2;
  const al = (d[0] * s.e1[0] + d[1] * s.e1[1]) / n1;
  const be = (d[0] * s.e2[0] + d[1] * s.e2[1]) / n2;
  return al * al + be * be <= grow * grow;
}

/** A world point's plane coordinates. */
export function toPlane(x, plane) {
  return [x[plane.axes[0]], x[plane.axes[1]]];
}

// ---- ticks ---------------------------------------------------------------------------------

function niceStep(range, n) {
  const raw = range / n;
  const e = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 2.5, 5, 10]) if (m * e >= raw) return m * e;
  return 10 * e;
}

export function fmtNum(v, digits = 4) {
  if (Math.abs(v) < 1e-12) return "0";
  const s = Number(v.toPrecision(digits)).toString();
  return s.replace("-", "\u2212");
}

// ---- the view ------------------------------------------------------------------------------

export class View {
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.box = [-1, 1, -1, 1];
    this.margin = { left: 52, right: 14, top: 14, bottom: 44 };
    this.resize();
  }

  /** Fits the canvas's backing store to its CSS size and the device's pixel ratio. */
  resize() {
    const r = this.canvas.getBoundingClientRect();
    const dpr = window.devicePixelRatio || 1;
    this.cssW = Math.max(200, Math.round(r.width));
    this.cssH = Math.max(200, Math.round(r.height));
    this.canvas.width = Math.round(this.cssW * dpr);
    this.canvas.height = Math.round(this.cssH * dpr);
    this.dpr = dpr;
    this.layout();
  }

  setBox(box) {
    this.box = box.slice();
    this.layout();
  }

  layout() {
    const m = this.margin;
    const w = this.cssW - m.left - m.right,
      h = this.cssH - m.top - m.bottom;
    const [u0, u1, v0, v1] = this.box;
    this.scale = Math.min(w / (u1 - u0), h / (v1 - v0)); // CSS px per world unit: square pixels
    this.plotW = (u1 - u0) * this.scale;
    this.plotH = (v1 - v0) * this.scale;
    this.left = m.left + (w - this.plotW) / 2;
    this.top = m.top + (h - this.plotH) / 2;
  }

  /** Plane point -> CSS px within the canvas. */
  toPx(p) {
    return [this.left + (p[0] - this.box[0]) * this.scale, this.top + (this.box[3] - p[1]) * this.scale];
  }

  /** CSS px within the canvas -> plane point. */
  toWorld(px, py) {
    return [this.box[0] + (px - this.left) / this.scale, this.box[3] - (py - this.top) / this.scale];
  }

  /**
   * Draws the scene: { plane, world, sections, target, images: [{img, box, alpha}],
   * equilibria, paths, ends, selected, handles, axisNames }.
   */
  draw(scene) {
    const ctx = this.ctx;
    ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    ctx.fillStyle = "#fff";
    ctx.fillRect(0, 0, this.cssW, this.cssH);
    const [L, T, W, H] = [this.left, this.top, this.plotW, this.plotH];

    ctx.save();
    ctx.beginPath();
    ctx.rect(L, T, W, H);
    ctx.clip();
    const ws = scene.workspace;
    const haveImage = scene.images.some((im) => im && im.img);
    for (const im of scene.images) {
      if (!im || !im.img) continue;
      const [a, b] = this.toPx([im.box[0], im.box[3]]);
      const [c, d] = this.toPx([im.box[1], im.box[2]]);
      ctx.imageSmoothingEnabled = false;
      ctx.globalAlpha = im.alpha ?? 1;
      ctx.drawImage(im.img, a, b, c - a, d - b);
      ctx.globalAlpha = 1;
    }
    // workspace outline
    if (ws) {
      const [cx, cy] = this.toPx(ws.c);
      ctx.beginPath();
      ctx.arc(cx, cy, ws.r * this.scale, 0, 2 * Math.PI);
      ctx.lineWidth = 1.2;
      ctx.strokeStyle = EDGE;
      ctx.stroke();
    }
    // obstacles: filled dark where no raster shows them yet, outlined always
    scene.sections.forEach((s, i) => {
      if (!s) return;
      this.ellipsePath(s);
      if (!haveImage || scene.staleShapes) {
        ctx.fillStyle = OBSTACLE;
        ctx.globalAlpha = haveImage ? 0.8 : 1;
        ctx.fill();
        ctx.globalAlpha = 1;
      }
      ctx.lineWidth = i === scene.selected ? 2.5 : 1.2;
      ctx.strokeStyle = i === scene.selected ? "#ffcc00" : EDGE;
      ctx.stroke();
      if (i === scene.selected) {
        ctx.lineWidth = 1;
        ctx.strokeStyle = EDGE;
        ctx.stroke();
      }
    });
    // trajectory
    for (const path of scene.paths || []) {
      if (path.length < 2) continue;
      ctx.beginPath();
      path.forEach((p, j) => {
        const [x, y] = this.toPx(p);
        if (j === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      });
      ctx.lineWidth = 2.4;
      ctx.strokeStyle = "#fff";
      ctx.stroke();
      ctx.lineWidth = 1.3;
      ctx.strokeStyle = EDGE;
      ctx.stroke();
    }
    for (const e of scene.ends || []) this.marker(e.kind, this.toPx(e.at));
    // equilibria
    for (const e of scene.equilibria || []) {
      ctx.globalAlpha = e.offPlane ? 0.35 : 1;
      this.marker(e.kind, this.toPx(e.at));
      ctx.globalAlpha = 1;
    }
    if (scene.target) this.marker("target", this.toPx(scene.target));
    // handles of the selection
    for (const h of scene.handles || []) {
      const [x, y] = this.toPx(h.at);
      if (h.from) {
        const [fx, fy] = this.toPx(h.from);
        ctx.beginPath();
        ctx.moveTo(fx, fy);
        ctx.lineTo(x, y);
        ctx.setLineDash([3, 3]);
        ctx.lineWidth = 1;
        ctx.strokeStyle = "#333";
        ctx.stroke();
        ctx.setLineDash([]);
      }
      ctx.beginPath();
      if (h.kind === "rotate") ctx.arc(x, y, 5.5, 0, 2 * Math.PI);
      else ctx.rect(x - 4.5, y - 4.5, 9, 9);
      ctx.fillStyle = h.kind === "move" ? "#ffcc00" : h.kind === "rotate" ? "#7fd4ff" : "#fff";
      ctx.fill();
      ctx.lineWidth = 1.2;
      ctx.strokeStyle = EDGE;
      ctx.stroke();
    }
    ctx.restore();
    this.axes(scene.axisNames || ["x", "y"]);
  }

  ellipsePath(s) {
    const ctx = this.ctx;
    ctx.beginPath();
    const n = 96;
    for (let j = 0; j <= n; j++) {
      const t = (2 * Math.PI * j) / n;
      const p = [s.c[0] + Math.cos(t) * s.e1[0] + Math.sin(t) * s.e2[0], s.c[1] + Math.cos(t) * s.e1[1] + Math.sin(t) * s.e2[1]];
      const [x, y] = this.toPx(p);
      if (j === 0) ctx.moveTo(x, y);
      else ctx.lineTo(x, y);
    }
    ctx.closePath();
  }

  /** The figures' markers: target, minimum, saddle, source, degenerate, start, reached, stalled, collision. */
  marker(kind, [x, y]) {
    const ctx = this.ctx;
    const u = 1.5;
    ctx.beginPath();
    let fill = "#fff";
    switch (kind) {
      case "target":
        ctx.arc(x, y, 4 * u, 0, 2 * Math.PI);
        break;
      case "minimum":
        ctx.rect(x - 3.5 * u, y - 3.5 * u, 7 * u, 7 * u);
        fill = MINIMUM;
        break;
      case "saddle": {
        const r = 4.5 * u;
        ctx.moveTo(x, y - r);
        ctx.lineTo(x + 0.87 * r, y + 0.5 * r);
        ctx.lineTo(x - 0.87 * r, y + 0.5 * r);
        ctx.closePath();
        break;
      }
      case "source":
      case "degenerate": {
        const r = 4.5 * u;
        ctx.moveTo(x, y - r);
        ctx.lineTo(x + r, y);
        ctx.lineTo(x, y + r);
        ctx.lineTo(x - r, y);
        ctx.closePath();
        if (kind === "degenerate") fill = "rgb(150,150,150)";
        break;
      }
      case "start":
        ctx.arc(x, y, 2.5 * u, 0, 2 * Math.PI);
        fill = EDGE;
        break;
      case "reached":
        ctx.arc(x, y, 2.8 * u, 0, 2 * Math.PI);
        break;
      case "stalled":
        for (let k = 0; k < 10; k++) {
          const r = (k % 2 === 0 ? 5 : 2) * u;
          const a = -Math.PI / 2 + (k * Math.PI) / 5;
          const px = x + r * Math.cos(a),
            py = y + r * Math.sin(a);
          if (k === 0) ctx.moveTo(px, py);
          else ctx.lineTo(px, py);
        }
        ctx.closePath();
        fill = MINIMUM;
        break;
      case "collision": {
        const d = 3.5 * u;
        ctx.moveTo(x - d, y - d);
        ctx.lineTo(x + d, y + d);
        ctx.moveTo(x - d, y + d);
        ctx.lineTo(x + d, y - d);
        ctx.lineWidth = 2.5;
        ctx.strokeStyle = EDGE;
        ctx.stroke();
        return;
      }
      default:
        ctx.arc(x, y, 3 * u, 0, 2 * Math.PI);
    }
    ctx.fillStyle = fill;
    ctx.fill();
    ctx.lineWidth = 1;
    ctx.strokeStyle = EDGE;
    ctx.stroke();
  }

  axes([xname, yname]) {
    const ctx = this.ctx;
    const [L, T, W, H] = [this.left, this.top, this.plotW, this.plotH];
    ctx.lineWidth = 1;
    ctx.strokeStyle = EDGE;
    ctx.strokeRect(L + 0.5, T + 0.5, W, H);
    ctx.fillStyle = EDGE;
    ctx.font = "12px 'DejaVu Sans', system-ui, sans-serif";
    const [u0, u1, v0, v1] = this.box;
    const tick = 5;
    const su = niceStep(u1 - u0, 5),
      sv = niceStep(v1 - v0, 5);
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    for (let u = Math.ceil(u0 / su - 1e-9) * su; u <= u1 + 1e-9 * su; u += su) {
      const [x] = this.toPx([u, v0]);
      ctx.beginPath();
      ctx.moveTo(x, T + H);
      ctx.lineTo(x, T + H + tick);
      ctx.stroke();
      ctx.fillText(fmtNum(u), x, T + H + tick + 2);
    }
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    for (let v = Math.ceil(v0 / sv - 1e-9) * sv; v <= v1 + 1e-9 * sv; v += sv) {
      const [, y] = this.toPx([u0, v]);
      ctx.beginPath();
      ctx.moveTo(L, y);
      ctx.lineTo(L - tick, y);
      ctx.stroke();
      ctx.fillText(fmtNum(v), L - tick - 2, y);
    }
    ctx.font = "italic 13px 'DejaVu Sans', system-ui, sans-serif";
    ctx.textAlign = "center";
    ctx.textBaseline = "top";
    ctx.fillText(xname, L + W / 2, T + H + tick + 18);
    ctx.textAlign = "right";
    ctx.textBaseline = "middle";
    ctx.fillText(yname, L - 36, T + H / 2);
  }
}
