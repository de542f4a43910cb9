// The page of `dunetess view`. The server draws every frame; this script keeps the
// view (scene, camera, settings, hidden layers), turns the mouse into camera moves, and
// asks for frames: small ones while the view moves, the full one when it stops. At most
// one preview is in flight; a newer view waits for it and replaces any view waiting
// before it, so frames never queue up behind a drag. A full frame cancels whatever is in
// flight. `window.dunetess` exposes the state to tests and to the latency script.
"use strict";

const errors = [];
window.addEventListener("error", (e) => errors.push(String(e.message)));
window.addEventListener("unhandledrejection", (e) => errors.push(String(e.reason)));
for (const level of ["error", "warn"]) {
  const original = console[level].bind(console);
  console[level] = (...args) => {
    errors.push(`console.${level}: ${args.join(" ")}`);
    original(...args);
  };
}

const $ = (id) => document.getElementById(id);
const stage = $("stage");
const frameImg = $("frame");

// Vectors of three numbers.
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [
  a[1] * b[2] - a[2] * b[1],
  a[2] * b[0] - a[0] * b[2],
  a[0] * b[1] - a[1] * b[0],
];
const len = (a) => Math.sqrt(dot(a, a));
const unit = (a) => scale(a, 1 / len(a));
// Rodrigues' rotation of v about the unit axis k by angle t.
function rotate(v, k, t) {
  const c = Math.cos(t), s = Math.sin(t);
  return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
}

const S = {
  info: null,
  scene: null,
  cam: null,
  cam0: null,
  sets: {},
  hide: new Set(),
  gpu: false,
  size: null, // [w, h] set by a script; otherwise the stage's size in device pixels
  client: Math.random().toString(36).slice(2) + Date.now().toString(36),
  seq: 0,
  shownSeq: 0,
  frames: 0,
  fullFrames: 0,
  inflight: null, // { seq, preview, ctrl }
  waiting: null, // the preview view waiting for the one in flight
  lastFull: null, // { blob, query, seq }
  lastPick: null,
  lastCheck: null,
  lastError: null,
  lastLatencyMs: null,
};

function frameSize() {
  if (S.size) return S.size;
  const dpr = window.devicePixelRatio || 1;
  let w = Math.max(1, Math.round(stage.clientWidth * dpr));
  let h = Math.max(1, Math.round(stage.clientHeight * dpr));
  const k = Math.min(1, 4096 / w, 4096 / h, Math.sqrt((4096 * 2304) / (w * h)));
  return [Math.max(1, Math.floor(w * k)), Math.max(1, Math.floor(h * k))];
}

// The query of the current view: what the server turns into a scene file.
function viewQuery() {
  const p = new URLSearchParams();
  const c = S.cam;
  const [w, h] = frameSize();
  p.set("scene", S.scene.name);
  p.set("w", w);
  p.set("h", h);
  p.set("eye", c.eye.join(","));
  p.set("target", c.target.join(","));
  p.set("up", c.up.join(","));
  if (c.projection === "perspective") p.set("fov_y", c.fov_y);
  else p.set("height", c.height);
  p.set("near", c.near);
  p.set("far", c.far);
  for (const [k, v] of Object.entries(S.sets)) p.append("set", `${k}=${v}`);
  if (S.hide.size) p.set("hide", [...S.hide].join(","));
  if (S.gpu) p.set("path", "gpu");
  return p;
}

function showError(text) {
  S.lastError = text;
  const el = $("status");
  el.textContent = text;
  el.className = "error";
}

function showStatus(text) {
  const el = $("status");
  el.textContent = text;
  el.className = "";
}

// Fetches and decodes one frame; resolves to null where the server dropped it as
// overtaken or the fetch was cancelled.
async function fetchFrame(query, signal) {
  const t0 = performance.now();
  const r = await fetch("/frame?" + query, { signal });
  if (r.status === 409) return null;
  if (!r.ok) throw new Error(await r.text());
  const blob = await r.blob();
  const url = URL.createObjectURL(blob);
  const img = new Image();
  img.src = url;
  await img.decode();
  return {
    blob,
    url,
    ms: performance.now() - t0,
    size: r.headers.get("x-frame-size"),
    drawMs: r.headers.get("x-draw-ms"),
  };
}

function requestFrame(preview) {
  if (!S.scene) return;
  if (preview && S.inflight) {
    S.waiting = true;
    return;
  }
  if (!preview) S.waiting = null;
  if (S.inflight) S.inflight.ctrl.abort();
  const seq = ++S.seq;
  const view = viewQuery();
  const q = new URLSearchParams(view);
  q.set("client", S.client);
  q.set("seq", seq);
  if (preview) q.set("preview", "1");
  const ctrl = new AbortController();
  const mine = { seq, preview, ctrl };
  S.inflight = mine;
  fetchFrame(q, ctrl.signal)
    .then((f) => {
      if (!f) return;
      if (seq < S.shownSeq) {
        URL.revokeObjectURL(f.url);
        return;
      }
      S.shownSeq = seq;
      const old = frameImg.src;
      frameImg.src = f.url;
      if (old.startsWith("blob:")) URL.revokeObjectURL(old);
      S.frames += 1;
      S.lastLatencyMs = f.ms;
      if (!preview) {
        S.fullFrames += 1;
        S.lastFull = { blob: f.blob, query: view.toString(), seq };
      }
      showStatus(
        `${preview ? "preview" : "frame"} ${f.size}, ${f.ms.toFixed(0)} ms` +
          ` (drawn in ${f.drawMs} ms)${S.gpu ? ", GPU path" : ""}`,
      );
      if (!preview && $("show-diff").checked) refreshCheck();
    })
    .catch((e) => {
      if (e.name !== "AbortError") showError(String(e.message || e));
    })
    .finally(() => {
      if (S.inflight === mine) {
        S.inflight = null;
        if (S.waiting) {
          S.waiting = null;
          requestFrame(true);
        }
      }
    });
}

let settleTimer = null;
// A preview now and the full frame once the view has been still for a moment.
function moved() {
  requestFrame(true);
  clearTimeout(settleTimer);
  settleTimer = setTimeout(() => requestFrame(false), 250);
}

// Camera moves: orbit about the target (world z, then the camera's horizontal axis),
// pan in the view plane, zoom toward the point under the cursor.
function orbit(dx, dy) {
  const c = S.cam;
  const z = [0, 0, 1];
  let off = sub(c.eye, c.target);
  let up = c.up;
  const az = -dx * 0.006, el = -dy * 0.006;
  off = rotate(off, z, az);
  up = rotate(up, z, az);
  const right = unit(cross(scale(off, -1), up));
  off = rotate(off, right, el);
  up = rotate(up, right, el);
  c.eye = add(c.target, off);
  c.up = unit(up);
}

function basis() {
  const c = S.cam;
  const fwd = unit(sub(c.target, c.eye));
  const right = unit(cross(fwd, c.up));
  return { fwd, right, up: cross(right, fwd) };
}

function pan(dx, dy) {
  const c = S.cam;
  const b = basis();
  const hPx = stage.clientHeight;
  const perPx =
    c.projection === "perspective"
      ? (2 * len(sub(c.target, c.eye)) * Math.tan((c.fov_y * Math.PI) / 360)) / hPx
      : c.height / hPx;
  const d = add(scale(b.right, -dx * perPx), scale(b.up, dy * perPx));
  c.eye = add(c.eye, d);
  c.target = add(c.target, d);
}

function zoom(s, px, py) {
  const c = S.cam;
  const b = basis();
  const W = stage.clientWidth, H = stage.clientHeight;
  const nx = (2 * px) / W - 1, ny = 1 - (2 * py) / H;
  const dist = len(sub(c.target, c.eye));
  if (c.projection === "perspective") {
    const t = Math.tan((c.fov_y * Math.PI) / 360);
    const ray = add(b.fwd, add(scale(b.right, (nx * t * W) / H), scale(b.up, ny * t)));
    const p = add(c.eye, scale(ray, dist));
    c.eye = add(p, scale(sub(c.eye, p), s));
    c.target = add(p, scale(sub(c.target, p), s));
    const d0 = len(sub(S.cam0.target, S.cam0.eye));
    const r = (dist * s) / d0;
    c.near = S.cam0.near * Math.min(1, r);
    c.far = S.cam0.far * Math.max(1, r);
  } else {
    const half = c.height / 2;
    const p = add(c.target, add(scale(b.right, (nx * half * W) / H), scale(b.up, ny * half)));
    const t = add(p, scale(sub(c.target, p), s));
    c.eye = add(c.eye, sub(t, c.target));
    c.target = t;
    c.height *= s;
  }
}

// Mouse handling: a press that moves under 4 px is a click (a pick).
let drag = null;
stage.addEventListener("contextmenu", (e) => e.preventDefault());
stage.addEventListener("mousedown", (e) => {
  drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, moved: false,
    pan: e.shiftKey || e.button === 2 };
  stage.classList.add("dragging");
  e.preventDefault();
});
window.addEventListener("mousemove", (e) => {
  if (!drag) return;
  const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
  if (!drag.moved && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 4) return;
  drag.moved = true;
  drag.x = e.clientX;
  drag.y = e.clientY;
  if (drag.pan) pan(dx, dy);
  else orbit(dx, dy);
  requestFrame(true);
});
window.addEventListener("mouseup", (e) => {
  if (!drag) return;
  const d = drag;
  drag = null;
  stage.classList.remove("dragging");
  if (d.moved) requestFrame(false);
  else pickAt(e.clientX, e.clientY);
});
stage.addEventListener(
  "wheel",
  (e) => {
    e.preventDefault();
    const r = stage.getBoundingClientRect();
    zoom(Math.exp(Math.sign(e.deltaY) * 0.12), e.clientX - r.left, e.clientY - r.top);
    moved();
  },
  { passive: false },
);
let resizeTimer = null;
window.addEventListener("resize", () => {
  clearTimeout(resizeTimer);
  resizeTimer = setTimeout(() => requestFrame(false), 150);
});

async function pickAt(clientX, clientY) {
  const r = frameImg.getBoundingClientRect();
  const [w, h] = frameSize();
  const x = Math.floor(((clientX - r.left) * w) / r.width);
  const y = Math.floor(((clientY - r.top) * h) / r.height);
  if (x < 0 || y < 0 || x >= w || y >= h) return;
  const q = viewQuery();
  q.set("x", x);
  q.set("y", y);
  const resp = await fetch("/pick?" + q);
  if (!resp.ok) {
    showError(await resp.text());
    return;
  }
  const v = await resp.json();
  S.lastPick = { query: q.toString(), answer: v };
  $("pick").textContent = describePick(v);
}

function describePick(v) {
  const f = (a) => (Array.isArray(a) ? a.map((x) => +Number(x).toPrecision(7)).join(", ") : a);
  switch (v.what) {
    case "point":
      return `pixel ${v.pixel}: survey point ${v.index}\nat ${f(v.position)}\nerror ${v.error} m`;
    case "surface":
      return (
        `pixel ${v.pixel}: surface, patch ${v.patch}\nat ${f(v.position)}` +
        (v.uv ? `\n(u, v) ${f(v.uv)}, element ${v.element}\nheight ${v.height}` : "") +
        (v.tile ? `\ntile ${v.tile}` : "")
      );
    case "glyph":
      return (
        `pixel ${v.pixel}: glyph ${v.instance}\nat ${f(v.center)}, height ${v.height}\n` +
        `vector ${f(v.vector)}\ncolour value ${v.color_value}` +
        (v.certainty_value != null ? `\ncertainty ${v.certainty_value}` : "")
      );
    default:
      return `pixel ${v.pixel}: nothing`;
  }
}

function saveView() {
  const a = document.createElement("a");
  a.href = "/view.toml?" + viewQuery();
  a.download = `${S.scene.name}-view.toml`;
  document.body.appendChild(a);
  a.click();
  a.remove();
}

async function refreshCheck() {
  const el = $("check");
  if (!$("show-diff").checked) {
    $("diff").hidden = true;
    el.textContent = "";
    return;
  }
  el.textContent = "comparing the paths...";
  const r = await fetch("/check?" + viewQuery());
  if (!r.ok) {
    el.textContent = await r.text();
    return;
  }
  const v = await r.json();
  S.lastCheck = v;
  $("diff").src = v.diff_png;
  $("diff").hidden = false;
  const rep = v.report;
  el.textContent =
    `${v.passed ? "within" : "beyond"} the scene's [check] bounds (${v.renderer})\n` +
    `exact ${(100 * rep.exact.equal / rep.exact.total).toFixed(2)}% of pixels\n` +
    `ids unequal: ${v.ids.mismatched} of ${v.ids.pixels}\n` +
    v.failures.join("\n");
}

// The panel: one control per setting of the layers the scene has.
function tomlOf(s, raw) {
  switch (s.kind) {
    case "number":
      return String(Number(raw));
    case "choice":
      return JSON.stringify(raw);
    case "flags":
      return "[" + raw.map((x) => JSON.stringify(x)).join(", ") + "]";
    case "range": {
      const t = String(raw).trim();
      if (t === "" || t === "auto") return '"auto"';
      return "[" + t.split(",").map((x) => String(Number(x))).join(", ") + "]";
    }
    case "color_source": {
      const t = String(raw).trim();
      return t === "" || t === "length" ? '"length"' : `{ channel = ${JSON.stringify(t)} }`;
    }
  }
  return String(raw);
}

function shown(s, v) {
  if (s.kind === "range") {
    if (Array.isArray(v)) return v.join(",");
    if (v && typeof v === "object") return `${v.min},${v.max}`;
    return "auto";
  }
  if (s.kind === "color_source") return v && typeof v === "object" ? v.channel : "length";
  return v;
}

function buildPanel() {
  const box = $("settings");
  box.textContent = "";
  const layersBox = $("layers");
  layersBox.querySelectorAll("label").forEach((l) => l.remove());
  for (const layer of S.scene.layers) {
    const label = document.createElement("label");
    label.className = "row";
    const cb = document.createElement("input");
    cb.type = "checkbox";
    cb.id = `layer-${layer}`;
    cb.checked = !S.hide.has(layer);
    cb.addEventListener("change", () => {
      if (cb.checked) S.hide.delete(layer);
      else S.hide.add(layer);
      requestFrame(false);
    });
    label.append(cb, " " + layer);
    layersBox.append(label);
  }
  for (const layer of S.scene.layers) {
    const fs = document.createElement("fieldset");
    const legend = document.createElement("legend");
    legend.textContent = `[${layer}]`;
    fs.append(legend);
    for (const s of S.info.settings.filter((s) => s.layer === layer)) {
      const name = `${s.layer}.${s.key}`;
      const id = `set-${s.layer}-${s.key}`;
      const value = shown(s, S.scene.values[name] ?? s.default);
      const row = document.createElement("label");
      row.className = "row";
      row.append(s.key + " ");
      let input;
      const changed = (raw) => {
        // A number field being retyped is empty for a moment: nothing to draw yet.
        if (s.kind === "number" && (String(raw).trim() === "" || !Number.isFinite(Number(raw))))
          return;
        S.sets[name] = tomlOf(s, raw);
        requestFrame(false);
      };
      if (s.kind === "choice") {
        input = document.createElement("select");
        for (const o of s.options) input.append(new Option(o, o, false, o === value));
        input.addEventListener("change", () => changed(input.value));
      } else if (s.kind === "flags") {
        input = document.createElement("span");
        for (const o of s.options) {
          const cb = document.createElement("input");
          cb.type = "checkbox";
          cb.id = `${id}-${o}`;
          cb.value = o;
          cb.checked = Array.isArray(value) && value.includes(o);
          cb.addEventListener("change", () =>
            changed([...input.querySelectorAll("input:checked")].map((x) => x.value)),
          );
          input.append(cb, o + " ");
        }
      } else {
        input = document.createElement("input");
        input.type = s.kind === "number" ? "number" : "text";
        if (s.kind === "number") {
          input.step = "any";
          input.min = s.min;
        }
        input.value = value;
        input.addEventListener("change", () => changed(input.value));
      }
      input.id = id;
      row.append(input);
      fs.append(row);
    }
    box.append(fs);
  }
  // The epoch slider: the run's scenes of the same kind, in time order.
  const kind = S.scene.epoch && S.scene.epoch.kind;
  const series = kind ? S.info.scenes.filter((e) => e.epoch && e.epoch.kind === kind) : [];
  const slider = $("epoch");
  $("epochs").hidden = series.length < 2;
  slider.max = Math.max(0, series.length - 1);
  slider.value = Math.max(0, series.indexOf(S.scene));
  $("epoch-name").textContent = S.scene.name;
  slider.oninput = () => {
    const next = series[Number(slider.value)];
    if (next && next !== S.scene) setScene(next, true);
  };
}

function setScene(entry, keepView) {
  const sameKind =
    keepView && S.scene && S.scene.epoch && entry.epoch && S.scene.epoch.kind === entry.epoch.kind;
  S.scene = entry;
  $("scene").value = entry.name;
  if (!sameKind) {
    S.cam = JSON.parse(JSON.stringify(entry.camera));
    S.sets = {};
    S.hide = new Set();
  } else {
    // Keep the camera and the settings of the layers the new scene also has.
    for (const k of Object.keys(S.sets)) {
      if (!entry.layers.includes(k.split(".")[0])) delete S.sets[k];
    }
  }
  S.cam0 = JSON.parse(JSON.stringify(entry.camera));
  buildPanel();
  requestFrame(false);
}

async function start() {
  const r = await fetch("/api/scenes");
  S.info = await r.json();
  $("source").textContent = S.info.source;
  const sel = $("scene");
  for (const e of S.info.scenes) sel.append(new Option(e.name, e.name));
  sel.addEventListener("change", () =>
    setScene(S.info.scenes.find((e) => e.name === sel.value), false),
  );
  $("save").addEventListener("click", saveView);
  $("fold").addEventListener("click", () => {
    const folded = $("panel").classList.toggle("folded");
    $("fold").innerHTML = folded ? "&#x25BE;" : "&#x25B4;";
  });
  $("reset").addEventListener("click", () => {
    S.cam = JSON.parse(JSON.stringify(S.scene.camera));
    requestFrame(false);
  });
  if (S.info.gpu) {
    $("gpu-box").hidden = false;
    $("path-gpu").addEventListener("change", () => {
      S.gpu = $("path-gpu").checked;
      requestFrame(false);
    });
    $("show-diff").addEventListener("change", refreshCheck);
  }
  setScene(S.info.scenes[0], false);
}

// For tests and the latency script.
window.dunetess = {
  S,
  errors,
  viewQuery: () => viewQuery().toString(),
  // Resolves once the newest view's full frame is shown.
  settled: () =>
    new Promise((resolve) => {
      const poll = () => {
        if (!S.inflight && !S.waiting && S.lastFull && S.lastFull.seq === S.seq) resolve(S.seq);
        else setTimeout(poll, 20);
      };
      poll();
    }),
  lastFullBase64: () =>
    new Promise((resolve) => {
      const fr = new FileReader();
      fr.onload = () => resolve(String(fr.result).split(",")[1]);
      fr.readAsDataURL(S.lastFull.blob);
    }),
  // A scripted orbit: n frames, each one step further round, fetched one after another
  // and timed from the request to the decoded image.
  orbitBench: async (n, w, h, preview) => {
    S.size = [w, h];
    const times = [];
    for (let i = 0; i < n; i++) {
      orbit((2 * Math.PI) / n / 0.006, 0);
      const q = viewQuery();
      if (preview) q.set("preview", "1");
      const f = await fetchFrame(q);
      URL.revokeObjectURL(f.url);
      times.push(f.ms);
    }
    S.size = null;
    return times;
  },
};

start().catch((e) => showError(String(e.message || e)));
