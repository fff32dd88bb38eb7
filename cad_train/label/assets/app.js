// cad-label: edit one CAD border per frame (one vertex per direction) on a top view of the cloud.
// Every edit is kept in localStorage at once and saved to the server shortly after; a save only
// lands on the revision it was based on, so two tabs cannot overwrite each other unseen.
"use strict";

const CATEGORIES = [
  { name: "free", color: "#3ddc84" },
  { name: "thin", color: "#ff4fd8" },
  { name: "dynamic", color: "#ffb020" },
  { name: "negative", color: "#4aa3ff" },
  { name: "other", color: "#ff4040" },
];
const FREE = 0, OTHER = 4;
const PICK_PX = 10; // how near a vertex a press must be to drag it
const SAVE_DELAY_MS = 400;

const S = {
  session: null, index: 0, cloud: null, count: 0,
  depths: null, cats: null, source: "", revision: "none",
  undo: [], redo: [], brush: OTHER, showHistory: true, show3d: false,
  view: { x: 0, y: 0, scale: 20 }, pointer: null, stroke: null,
  dirty: false, saving: null, saveTimer: null, state: "idle", openedAt: 0,
};
window.cadLabel = S; // for tests and the curious

const $ = (id) => document.getElementById(id);
const pointsCanvas = $("points"), overlay = $("overlay");

// ---- server ---------------------------------------------------------------------------------
async function api(path, options = {}) {
  const response = await fetch(path, options);
  if (!response.ok) {
    let detail = {};
    try { detail = await response.json(); } catch (_) { /* not JSON */ }
    const error = new Error(detail.error || `${response.status} ${response.statusText}`);
    error.status = response.status;
    error.detail = detail;
    throw error;
  }
  return response;
}
const postJSON = (path, body, method = "PUT", keepalive = false) =>
  api(path, { method, keepalive, headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });

// ---- frames ---------------------------------------------------------------------------------
const N = () => S.session.num_directions;
const R = () => S.session.radius;
const backupKey = () => `cad-label:${S.session.sequence}:${S.session.frames[S.index].name}`;

async function loadFrame(index) {
  if (index < 0 || index >= S.session.frames.length || S.loading) return;
  S.loading = true;
  await flush();
  S.index = index;
  showMessage("");
  setStatus("idle", "loading...");
  S.cloud = new Float32Array(0); S.count = 0;
  try {
    S.cloud = new Float32Array(await api(`/api/frames/${index}/cloud`).then((r) => r.arrayBuffer()));
    S.count = S.cloud.length / 5;
    const label = await api(`/api/frames/${index}/label`).then((r) => r.json());
    S.depths = Float64Array.from(label.depths);
    S.cats = Uint8Array.from(label.categories);
    S.conf = label.confidence ? Float32Array.from(label.confidence) : null; // an auto-label's, per direction
    S.source = label.source;
    S.revision = label.revision;
    S.undo = []; S.redo = [];
    S.dirty = false;
    S.openedAt = performance.now();
    const backup = JSON.parse(localStorage.getItem(backupKey()) || "null");
    if (backup && backup.base === S.revision) { // edits a closed or crashed tab did not save
      S.depths = Float64Array.from(backup.depths);
      S.cats = Uint8Array.from(backup.categories);
      markDirty("restored unsaved edits of this frame");
    } else {
      localStorage.removeItem(backupKey());
      setStatus(label.source === "labels" ? "saved" : "idle",
        label.source === "labels" ? "labelled (file)" : `pre-fill: ${label.source} (not saved yet)`);
    }
    S.editable = true;
  } catch (error) {
    S.depths = null; S.editable = false;
    showMessage(`Frame ${S.session.frames[index].name} cannot be edited: ${error.message}`);
    setStatus("error", error.message);
  }
  S.loading = false;
  updateSide();
  renderPoints();
  renderOverlay();
  if (S.show3d) View3D.show(S);
}

function snapshot() { return { depths: S.depths.slice(), cats: S.cats.slice() }; }
function restore(snap) { S.depths = snap.depths.slice(); S.cats = snap.cats.slice(); }
function same(a) { return a.depths.every((d, j) => d === S.depths[j]) && a.cats.every((c, j) => c === S.cats[j]); }

function commit(before) { // one undo step, if anything changed
  if (same(before)) return;
  S.undo.push(before);
  S.redo = [];
  markDirty();
}

function markDirty(note) {
  S.dirty = true;
  localStorage.setItem(backupKey(), JSON.stringify({
    depths: Array.from(S.depths), categories: Array.from(S.cats), base: S.revision,
  }));
  setStatus("unsaved", note || "unsaved edits");
  clearTimeout(S.saveTimer);
  S.saveTimer = setTimeout(save, SAVE_DELAY_MS);
  renderOverlay();
  if (S.show3d) View3D.show(S);
}

async function save() {
  clearTimeout(S.saveTimer);
  if (!S.dirty || !S.depths) return;
  if (S.saving) { await S.saving; return save(); }
  const index = S.index, key = backupKey();
  const body = { depths: Array.from(S.depths, (d) => Math.round(d * 1e4) / 1e4), categories: Array.from(S.cats), base: S.revision };
  S.dirty = false;
  setStatus("saving", "saving...");
  S.saving = postJSON(`/api/frames/${index}/label`, body).then((r) => r.json()).then((reply) => {
    if (index === S.index) S.revision = reply.revision;
    if (!S.dirty) localStorage.removeItem(key);
    S.session.frames[index].labelled = true;
    S.session.labelled = reply.labelled;
    if (index === S.index) S.source = "labels";
    const seconds = ((performance.now() - S.openedAt) / 1000).toFixed(0);
    if (index === S.index && !S.dirty) setStatus("saved", `saved (${seconds} s on this frame)`);
    updateSide();
  }).catch((error) => {
    if (index === S.index) S.dirty = true; // kept in localStorage too; the next edit retries
    if (error.status === 409) {
      setStatus("conflict", "This frame was saved from another tab or tool since it was opened. " +
        "Your edits are kept here (and in undo); reload the frame (L, or the reload button) to see the other version.");
    } else {
      setStatus("error", `not saved: ${error.message}. Your edits are kept in this browser; the next edit retries.`);
    }
  }).finally(() => { S.saving = null; });
  await S.saving;
}

async function flush() {
  if (S.dirty && S.state !== "conflict") await save();
  else if (S.saving) await S.saving;
}

async function reload() { S.dirty = false; clearTimeout(S.saveTimer); localStorage.removeItem(backupKey()); await loadFrame(S.index); }

async function unlabel() { // the frame's label files go; its border stays one undo step away
  if (!S.editable || !S.session.frames[S.index].labelled) return;
  clearTimeout(S.saveTimer);
  if (S.saving) await S.saving;
  const before = snapshot(), index = S.index;
  try {
    const reply = await postJSON(`/api/frames/${index}/label`, { unlabel: true, base: S.revision }).then((r) => r.json());
    S.session.frames[index].labelled = false;
    S.session.labelled = reply.labelled;
    S.dirty = false;
    localStorage.removeItem(backupKey());
  } catch (error) {
    setStatus(error.status === 409 ? "conflict" : "error", `not un-labelled: ${error.message}`);
    return;
  }
  await loadFrame(index);
  if (S.index === index && S.editable) {
    S.undo = [before];
    setStatus("idle", `un-labelled: pre-fill ${S.source} (Ctrl+Z brings the border back)`);
  }
}

async function carryToNext() {
  if (!S.editable || S.index + 1 >= S.session.frames.length) return;
  let carried;
  try {
    carried = await postJSON(`/api/frames/${S.index}/carry`,
      { depths: Array.from(S.depths), categories: Array.from(S.cats) }, "POST").then((r) => r.json());
  } catch (error) { setStatus("error", `copy failed: ${error.message}`); return; }
  const target = S.index + 1;
  await loadFrame(target);
  if (S.index !== target || !S.editable) return; // another load was under way, or the frame cannot be edited
  if (S.source === "labels" && !confirm("The next frame is labelled already. Replace its border with the copied one? (Undo brings it back.)")) return;
  const before = snapshot();
  S.depths = Float64Array.from(carried.depths);
  S.cats = Uint8Array.from(carried.categories);
  commit(before);
}

// ---- editing --------------------------------------------------------------------------------
function rayAt(x, y) {
  const n = N();
  return ((Math.floor((Math.atan2(y, x) + Math.PI) / (2 * Math.PI / n)) % n) + n) % n;
}
const angle = (j) => -Math.PI + (j + 0.5) * 2 * Math.PI / N();
function arc(from, to) { // the directions from `from` to `to`, the short way round
  const n = N();
  let delta = ((to - from) % n + n) % n;
  const step = delta <= n / 2 ? 1 : -1;
  if (step < 0) delta = n - delta;
  const out = [];
  for (let k = 0; k <= delta; k++) out.push(((from + step * k) % n + n) % n);
  return out;
}
function categoryFor(depth) {
  if (depth >= R() - 1e-6) return FREE;
  return S.brush === FREE ? OTHER : S.brush;
}
function setRay(j, depth) {
  S.depths[j] = Math.min(Math.max(depth, 0), R());
  S.cats[j] = categoryFor(S.depths[j]);
  if (S.conf) S.conf[j] = 1; // looked at now
}
const LOW_CONFIDENCE = 0.5; // below: cad-train autolabel abstained; drawn dashed and counted in the side panel
function lowConfidence() { return S.conf ? S.conf.filter((c) => c < LOW_CONFIDENCE).length : 0; }

const SNAP_PAIR = 0.3; // m; a snap needs two returns this close in its direction (one is noise)

function bandRanges() { // per direction, the sorted ranges of current points in the blocking band
  if (S.band && S.band.cloud === S.cloud && S.band.n === N()) return S.band.rays;
  const rays = Array.from({ length: N() }, () => []);
  const c = S.cloud, step = S.session.step_height, top = S.session.vehicle_height;
  for (let i = 0; i < S.count; i++) {
    const o = 5 * i;
    if (c[o + 4] !== 0 || c[o + 3] <= step || c[o + 3] >= top) continue;
    rays[rayAt(c[o], c[o + 1])].push(Math.hypot(c[o], c[o + 1]));
  }
  rays.forEach((r) => r.sort((a, b) => a - b));
  S.band = { cloud: S.cloud, n: N(), rays };
  return rays;
}
function snapDepth(j) { // the nearest return above the step height with a second one beside it
  const r = bandRanges()[j];
  for (let i = 0; i + 1 < r.length; i++) if (r[i + 1] - r[i] <= SNAP_PAIR) return Math.min(r[i], R());
  return R();
}
function snap(all) {
  if (!S.editable) return;
  const before = snapshot();
  if (all) for (let j = 0; j < N(); j++) setRay(j, snapDepth(j));
  else if (S.pointer) { const j = rayAt(S.pointer.x, S.pointer.y); setRay(j, snapDepth(j)); }
  commit(before);
}
function undo() { if (S.undo.length) { S.redo.push(snapshot()); restore(S.undo.pop()); markDirty("undone"); } }
function redo() { if (S.redo.length) { S.undo.push(snapshot()); restore(S.redo.pop()); markDirty("redone"); } }
function accept() { if (S.editable) { markDirty("accepted"); save(); } }

// ---- view -----------------------------------------------------------------------------------
function toWorld(px, py) {
  const { x, y, scale } = S.view, w = overlay.width, h = overlay.height;
  return { x: x - (py - h / 2) / scale, y: y - (px - w / 2) / scale };
}
function toScreen(x, y) {
  const v = S.view, w = overlay.width, h = overlay.height;
  return [w / 2 - (y - v.y) * v.scale, h / 2 - (x - v.x) * v.scale];
}
function fitView() {
  S.view = { x: 0, y: 0, scale: Math.min(overlay.width, overlay.height) / (2.2 * R()) };
  renderPoints(); renderOverlay();
}
function resize() {
  for (const c of [pointsCanvas, overlay]) { c.width = c.clientWidth; c.height = c.clientHeight; }
  if (S.session) fitView();
}

function heightColor(h) {
  const s = S.session;
  if (h < -s.step_height) return [74, 108, 255];
  if (h <= s.step_height) return [120, 120, 120];
  if (h >= s.vehicle_height) return [58, 138, 154];
  const t = (h - s.step_height) / (s.vehicle_height - s.step_height);
  return [255, Math.round(220 - 170 * t), 32];
}
function renderPoints() {
  const ctx = pointsCanvas.getContext("2d"), w = pointsCanvas.width, h = pointsCanvas.height;
  const image = ctx.createImageData(w, h), px = image.data;
  for (let i = 0; i < px.length; i += 4) { px[i] = 17; px[i + 1] = 17; px[i + 2] = 17; px[i + 3] = 255; }
  const c = S.cloud;
  for (let pass = 1; pass >= 0 && c; pass--) { // history first, the current frame on top
    for (let i = 0; i < S.count; i++) {
      const o = 5 * i, current = c[o + 4] === 0;
      if (current !== (pass === 0) || (!current && !S.showHistory)) continue;
      const [sx, sy] = toScreen(c[o], c[o + 1]);
      const ix = sx | 0, iy = sy | 0;
      if (ix < 0 || iy < 0 || ix >= w || iy >= h) continue;
      const rgb = heightColor(c[o + 3]), k = 4 * (iy * w + ix), f = current ? 1 : 0.45;
      px[k] = rgb[0] * f; px[k + 1] = rgb[1] * f; px[k + 2] = rgb[2] * f;
    }
  }
  ctx.putImageData(image, 0, 0);
}
function renderOverlay() {
  const ctx = overlay.getContext("2d");
  ctx.clearRect(0, 0, overlay.width, overlay.height);
  if (!S.session) return;
  const [ox, oy] = toScreen(0, 0), scale = S.view.scale;
  ctx.lineWidth = 1;
  for (let r = 5; r <= R() + 1e-6; r += 5) { // 5 m rings; the grid's radius brighter
    ctx.strokeStyle = r > R() - 5 ? "#777" : "#444";
    ctx.beginPath(); ctx.arc(ox, oy, r * scale, 0, 2 * Math.PI); ctx.stroke();
  }
  ctx.fillStyle = "#fff"; ctx.beginPath(); ctx.moveTo(ox, oy - 8); ctx.lineTo(ox - 5, oy + 5); ctx.lineTo(ox + 5, oy + 5); ctx.fill();
  if (!S.depths) return;
  const n = N(), vertex = (j) => toScreen(S.depths[j] * Math.cos(angle(j)), S.depths[j] * Math.sin(angle(j)));
  ctx.lineWidth = 2;
  for (let j = 0; j < n; j++) {
    const a = vertex(j), b = vertex((j + 1) % n);
    ctx.strokeStyle = CATEGORIES[S.cats[j]].color;
    ctx.setLineDash(S.conf && S.conf[j] < LOW_CONFIDENCE ? [3, 3] : []); // the auto-label is unsure here
    ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
  }
  ctx.setLineDash([]);
  if (scale * 2 * Math.PI * 5 / n > 6) { // vertices, once they are apart
    for (let j = 0; j < n; j++) {
      const a = vertex(j); ctx.fillStyle = CATEGORIES[S.cats[j]].color; ctx.fillRect(a[0] - 1.5, a[1] - 1.5, 3, 3);
    }
  }
  if (S.pointer) {
    const j = rayAt(S.pointer.x, S.pointer.y), end = toScreen(R() * Math.cos(angle(j)), R() * Math.sin(angle(j)));
    const v = vertex(j);
    ctx.strokeStyle = "rgba(255,255,255,0.35)"; ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(ox, oy); ctx.lineTo(end[0], end[1]); ctx.stroke();
    ctx.strokeStyle = "#fff"; ctx.beginPath(); ctx.arc(v[0], v[1], 5, 0, 2 * Math.PI); ctx.stroke();
    ctx.fillStyle = "#ddd"; ctx.font = "12px system-ui";
    const sure = S.conf ? `, confidence ${S.conf[j].toFixed(2)}` : "";
    ctx.fillText(`ray ${j}: ${S.depths[j].toFixed(2)} m, ${CATEGORIES[S.cats[j]].name}${sure}`, 10, overlay.height - 12);
  }
}

// ---- side panel -----------------------------------------------------------------------------
function setStatus(state, text) { S.state = state; const el = $("status"); el.dataset.state = state; el.textContent = text; }
function showMessage(text) { const el = $("message"); el.hidden = !text; el.textContent = text; }
function updateSide() {
  const s = S.session, f = s.frames[S.index];
  const unsure = lowConfidence() ? `; ${lowConfidence()} directions the auto-label is unsure of (dashed)` : "";
  $("where").textContent = `${s.sequence} / ${f.name}  (frame ${S.index + 1} of ${s.frames.length}, from ${S.source || "-"}${unsure})`;
  $("progress").textContent = `labelled ${s.frames.filter((x) => x.labelled).length} of ${s.frames.length} frames`;
  const strip = $("frames");
  if (strip.children.length !== s.frames.length) {
    strip.replaceChildren(...s.frames.map((_, i) => {
      const cell = document.createElement("span"); cell.title = s.frames[i].name; cell.onclick = () => loadFrame(i); return cell;
    }));
  }
  s.frames.forEach((x, i) => { strip.children[i].className = (x.labelled ? "done" : "") + (i === S.index ? " current" : ""); });
  [...$("brushes").children].forEach((b, i) => b.classList.toggle("active", i === S.brush));
  $("history").classList.toggle("on", S.showHistory);
  $("toggle3d").classList.toggle("on", S.show3d);
}
function setBrush(k) { S.brush = k; updateSide(); }
function toggle3d() {
  S.show3d = !S.show3d;
  $("view3d").hidden = !S.show3d;
  if (S.show3d) View3D.show(S);
  updateSide();
}

// ---- input ----------------------------------------------------------------------------------
function eventWorld(e) { const r = overlay.getBoundingClientRect(); return toWorld(e.clientX - r.left, e.clientY - r.top); }

overlay.addEventListener("pointerdown", (e) => {
  if (!S.session) return;
  overlay.setPointerCapture(e.pointerId);
  const p = eventWorld(e), j = S.depths ? rayAt(p.x, p.y) : 0;
  if (e.button !== 0 || !S.editable) { S.stroke = { mode: "pan", sx: e.clientX, sy: e.clientY, view: { ...S.view } }; return; }
  const v = toScreen(S.depths[j] * Math.cos(angle(j)), S.depths[j] * Math.sin(angle(j)));
  const r = overlay.getBoundingClientRect(), near = Math.hypot(v[0] - (e.clientX - r.left), v[1] - (e.clientY - r.top)) < PICK_PX;
  const mode = e.shiftKey ? "paint" : e.altKey ? "category" : near ? "drag" : "pan";
  S.stroke = { mode, from: j, before: snapshot(), sx: e.clientX, sy: e.clientY, view: { ...S.view } };
  applyStroke(p);
});
overlay.addEventListener("pointermove", (e) => {
  if (!S.session) return;
  S.pointer = eventWorld(e);
  if (S.stroke && S.stroke.mode === "pan") {
    const st = S.stroke;
    S.view.x = st.view.x + (e.clientY - st.sy) / S.view.scale;
    S.view.y = st.view.y + (e.clientX - st.sx) / S.view.scale;
    renderPoints();
  } else if (S.stroke) applyStroke(S.pointer);
  renderOverlay();
});
overlay.addEventListener("pointerup", () => {
  const st = S.stroke; S.stroke = null;
  if (st && st.mode !== "pan") commit(st.before);
});
overlay.addEventListener("pointerleave", () => { S.pointer = null; renderOverlay(); });
overlay.addEventListener("contextmenu", (e) => e.preventDefault());
overlay.addEventListener("wheel", (e) => {
  e.preventDefault();
  const r = overlay.getBoundingClientRect(), before = toWorld(e.clientX - r.left, e.clientY - r.top);
  S.view.scale *= Math.exp(-e.deltaY * 0.0015);
  const after = toWorld(e.clientX - r.left, e.clientY - r.top);
  S.view.x += before.x - after.x; S.view.y += before.y - after.y;
  renderPoints(); renderOverlay();
}, { passive: false });

function applyStroke(p) {
  const st = S.stroke, range = Math.hypot(p.x, p.y);
  if (st.mode === "drag") { setRay(st.from, range); }
  else if (st.mode === "paint" || st.mode === "category") {
    restore(st.before);
    for (const j of arc(st.from, rayAt(p.x, p.y))) {
      if (st.mode === "paint") setRay(j, S.brush === FREE ? R() : range);
      else if (S.brush === FREE) setRay(j, R());
      else if (S.depths[j] < R() - 1e-6) S.cats[j] = S.brush;
    }
  }
  renderOverlay();
}

document.addEventListener("keydown", (e) => {
  if (!S.session || e.target.tagName === "INPUT") return;
  const key = e.key.toLowerCase(), ctrl = e.ctrlKey || e.metaKey;
  if (ctrl && key === "z") { e.preventDefault(); return e.shiftKey ? redo() : undo(); }
  if (ctrl && key === "y") { e.preventDefault(); return redo(); }
  if (ctrl || e.altKey) return;
  if (key >= "1" && key <= "5") return setBrush(Number(key) - 1);
  const actions = {
    arrowleft: () => loadFrame(S.index - 1), a: () => loadFrame(S.index - 1),
    arrowright: () => loadFrame(S.index + 1), d: () => loadFrame(S.index + 1),
    n: carryToNext, s: () => snap(e.shiftKey), enter: accept, f: fitView, v: toggle3d,
    h: () => { S.showHistory = !S.showHistory; renderPoints(); updateSide(); },
    l: reload, u: unlabel,
  };
  if (actions[key]) { e.preventDefault(); actions[key](); }
});
window.addEventListener("beforeunload", () => { // a last save; the localStorage copy covers a failure
  if (S.dirty && S.depths) {
    postJSON(`/api/frames/${S.index}/label`, { depths: Array.from(S.depths), categories: Array.from(S.cats), base: S.revision }, "PUT", true);
  }
});

// ---- start ----------------------------------------------------------------------------------
async function start() {
  $("brushes").replaceChildren(...CATEGORIES.map((c, i) => {
    const b = document.createElement("button");
    b.innerHTML = `<i style="background:${c.color}"></i>${i + 1} ${c.name}`;
    b.onclick = () => setBrush(i);
    return b;
  }));
  const buttons = { prev: () => loadFrame(S.index - 1), next: () => loadFrame(S.index + 1), carry: carryToNext,
    accept, snap: () => snap(false), undo, redo, toggle3d, reload, unlabel,
    history: () => { S.showHistory = !S.showHistory; renderPoints(); updateSide(); } };
  for (const [id, fn] of Object.entries(buttons)) $(id).onclick = fn;
  try {
    S.session = await api("/api/session").then((r) => r.json());
  } catch (error) { showMessage(`cad-label server not reachable: ${error.message}`); return; }
  resize();
  window.addEventListener("resize", () => { resize(); renderPoints(); renderOverlay(); });
  const first = S.session.frames.findIndex((f) => !f.labelled);
  await loadFrame(first < 0 ? 0 : first);
  S.ready = true;
}
Object.assign(S, { toScreen, angle, loadFrame, render: () => { renderPoints(); renderOverlay(); } }); // for tests
start();
