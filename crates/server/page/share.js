// The view as a URL fragment, so that a link reproduces it:
// #world=<base64url of the TOML>&field=..&k=..&outer_barrier=on|off&eta=..&res=..&layers=a,b&slice=xy@0,0,2

export function b64urlEncode(text) {
  const bytes = new TextEncoder().encode(text);
  let bin = "";
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(bin).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}

export function b64urlDecode(s) {
  const b64 = s.replace(/-/g, "+").replace(/_/g, "/") + "===".slice((s.length + 3) % 4);
  const bin = atob(b64);
  return new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0)));
}

/** The fragment for the settings and the world's TOML. */
export function encodeFragment(toml, s) {
  const parts = [`world=${b64urlEncode(toml)}`];
  parts.push(`field=${s.field}`);
  parts.push(`k=${s.k}`);
  parts.push(`outer_barrier=${s.outer_barrier ? "on" : "off"}`);
  if (s.eta !== null && s.eta !== undefined && s.eta !== "") parts.push(`eta=${s.eta}`);
  parts.push(`res=${s.res}`);
  parts.push(`layers=${Object.keys(s.layers).filter((k) => s.layers[k]).join(",")}`);
  if (s.slice) parts.push(`slice=${encodeURIComponent(s.slice)}`);
  return "#" + parts.join("&");
}

/** What a fragment holds: { toml?, field?, k?, outer_barrier?, eta?, res?, layers?, slice? }. */
export function decodeFragment(hash) {
  const out = {};
  const h = (hash || "").replace(/^#/, "");
  if (!h) return out;
  for (const part of h.split("&")) {
    const i = part.indexOf("=");
    if (i < 0) continue;
    const key = part.slice(0, i),
      val = part.slice(i + 1);
    try {
      switch (key) {
        case "world":
          out.toml = b64urlDecode(val);
          break;
        case "field":
          if (val === "navigation" || val === "corrected") out.field = val;
          break;
        case "k":
        case "eta":
        case "res":
          if (val !== "" && Number.isFinite(Number(val))) out[key] = Number(val);
          break;
        case "outer_barrier":
          out.outer_barrier = val === "on" || val === "true" || val === "1";
          break;
        case "layers":
          out.layers = val ? val.split(",") : [];
          break;
        case "slice":
          out.slice = decodeURIComponent(val);
          break;
      }
    } catch {
      // a damaged part is skipped; the rest still applies
    }
  }
  return out;
}
