// The k panel: a continuation scan (POST /api/continue with "figure": "svg"), the server's
// plot inline, and k* and each branch's birth and death as buttons that move the k slider.

import { Channel, Cancelled } from "./api.js";
import { fmtNum } from "./view.js";

export class KPanel {
  /** host: { body(): the common request fields, setK(k), status(text), error(text) } */
  constructor(root, host) {
    this.root = root;
    this.host = host;
    this.channel = new Channel("continue");
    this.button = root.querySelector("[data-role=k-scan]");
    this.range = root.querySelector("[data-role=k-scan-range]");
    this.out = root.querySelector("[data-role=k-svg]");
    this.events = root.querySelector("[data-role=k-events]");
    this.note = root.querySelector("[data-role=k-note]");
    this.button.addEventListener("click", () => this.scan());
    this.out.title = "click to enlarge";
    this.out.addEventListener("click", () => this.out.classList.toggle("big"));
    document.addEventListener("keydown", (e) => {
      if (e.key === "Escape") this.out.classList.remove("big");
    });
    this.last = null;
  }

  busy() {
    return this.channel.busy;
  }

  async scan() {
    const ks = this.range.value.trim() || "1..200:1";
    this.note.textContent = `scanning k = ${ks} ...`;
    this.button.disabled = true;
    try {
      const body = { ...this.host.body(), ks, figure: "svg" };
      delete body.k;
      const r = await this.channel.post("/api/continue", body);
      this.last = r;
      this.show(r);
    } catch (e) {
      if (e instanceof Cancelled) {
        this.note.textContent = "scan cancelled";
      } else {
        this.note.textContent = "";
        this.host.error(`k scan: ${e.message}`);
      }
    } finally {
      this.button.disabled = false;
      if (this.host.idle) this.host.idle();
    }
  }

  /** Forgets a scan of another world or field. */
  stale() {
    if (this.last) this.note.textContent = "the scan below is of an earlier world or field: compute it again";
  }

  show(r) {
    this.out.innerHTML = r.svg || "";
    const svg = this.out.querySelector("svg");
    if (svg) {
      svg.removeAttribute("width");
      svg.removeAttribute("height");
      svg.style.width = "100%";
      svg.style.height = "auto";
    }
    this.events.textContent = "";
    const add = (label, k, cls) => {
      const b = document.createElement("button");
      b.type = "button";
      b.className = cls || "";
      b.textContent = label;
      b.dataset.k = k;
      b.addEventListener("click", () => this.host.setK(k));
      this.events.appendChild(b);
    };
    const ck = r.critical_k || {};
    if (ck.k_star !== null && ck.k_star !== undefined) add(`k* = ${fmtNum(ck.k_star, 5)}`, ck.k_star, "kstar");
    const events = [];
    const n = (r.ks || []).length;
    this.note.textContent = `${n} values of k, ${(r.branches || []).length} branches; k*: ${
      ck.k_star !== null && ck.k_star !== undefined ? fmtNum(ck.k_star, 5) : ck.status || "none"
    }`;
    for (const b of r.branches || []) {
      const kind = (b.types || []).join("/") || "equilibrium";
      const name = b.target ? "target" : `branch ${b.id} (${kind})`;
      if (b.born !== null && b.born !== undefined) events.push([b.born, `${name} born at k = ${fmtNum(b.born, 5)}`, "born"]);
      if (b.died !== null && b.died !== undefined) events.push([b.died, `${name} dies at k = ${fmtNum(b.died, 5)}`, "died"]);
    }
    events.sort((x, y) => x[0] - y[0]);
    for (const [k, label, cls] of events) add(label, k, cls);
  }
}
