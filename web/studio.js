// charanim studio: the page. Plain JS, no library, nothing from another site.
// The preview and the overlay work on a copy of the picture scaled in the page to a long side of
// PREVIEW_SIDE pixels; the export sends the original picture and the boxes scaled back to it.
"use strict";

const PREVIEW_SIDE = 480;
const $ = (id) => document.getElementById(id);

const state = {
  file: null,        // the picture as opened
  small: null,       // a canvas with the preview copy
  scale: 1,          // preview pixels per picture pixel
  second: null,      // a second picture (File)
  inspect: null,     // /api/inspect of the preview copy
  charBox: null,     // [x, y, w, h] in preview pixels
  charEdited: false, // the character's box was dragged: sent as extract.hint_rect
  partBox: null,     // [x, y, w, h] in preview pixels; sent as part.rect in box mode
  drag: null,
  generation: 0,     // the latest refresh; older answers are dropped
  timer: 0,
  reinspect: false,
  running: false,    // a refresh is waiting for the server: the next one starts when it ends
  pending: false,
};

function flag(name, value) { document.body.dataset[name] = value; }

async function errorOf(response) {
  try { return (await response.json()).error || response.statusText; } catch (e) { return response.statusText; }
}

async function post(path, form) {
  const response = await fetch(path, { method: "POST", body: form });
  if (!response.ok) throw new Error(await errorOf(response));
  return response;
}

function sleep(ms) { return new Promise((resolve) => setTimeout(resolve, ms)); }

// ---- settings --------------------------------------------------------------------------------

function scaledRect(r, k, width, height) {
  const x = Math.max(0, Math.round(r[0] * k)), y = Math.max(0, Math.round(r[1] * k));
  const w = Math.max(1, Math.min(width - x, Math.round(r[2] * k)));
  const h = Math.max(1, Math.min(height - y, Math.round(r[3] * k)));
  return [x, y, w, h];
}

// The config the page's controls make (a partial --save-config file); `full`: for the picture at
// its own size, else for the preview copy.
function config(full) {
  const k = full ? 1 / state.scale : 1;
  const width = full ? state.fullWidth : state.small.width;
  const height = full ? state.fullHeight : state.small.height;
  const c = {
    schedule: {
      frames: Number($("frames").value), fps: Number($("fps").value), hold: Number($("hold").value),
      loop: $("loop").value, easing: $("easing").value,
    },
    part: { mode: $("part").value },
  };
  if (c.part.mode === "rect" && state.partBox) c.part.rect = scaledRect(state.partBox, k, width, height);
  if (state.charEdited && state.charBox) c.extract = { hint_rect: scaledRect(state.charBox, k, width, height) };
  return c;
}

function useSecond() { return document.querySelector("input[name=motion]:checked").value === "second"; }

function canvasBlob(canvas) { return new Promise((resolve) => canvas.toBlob(resolve, "image/png")); }

// The multipart form of a request: the picture, the config and the second picture.
async function form(full) {
  const f = new FormData();
  const name = state.file.name || "picture.png";
  if (full) f.append("image", state.file, name);
  else f.append("image", await canvasBlob(state.small), name.replace(/\.[^.]*$/, "") + ".png");
  f.append("config", JSON.stringify(config(full)));
  if (useSecond() && state.second) {
    if (full) f.append("second", state.second, state.second.name);
    else f.append("second", await canvasBlob(await scaledCopy(state.second, state.small.width, state.small.height)), "second.png");
  }
  return f;
}

async function scaledCopy(file, width, height) {
  const bitmap = await createImageBitmap(file);
  const canvas = document.createElement("canvas");
  canvas.width = width;
  canvas.height = height;
  canvas.getContext("2d").drawImage(bitmap, 0, 0, width, height);
  return canvas;
}

// ---- opening a picture -------------------------------------------------------------------------

async function openPicture(file) {
  let bitmap;
  try {
    bitmap = await createImageBitmap(file);
  } catch (e) {
    $("found").textContent = file.name + ": this browser cannot show the picture";
    return;
  }
  state.file = file;
  state.fullWidth = bitmap.width;
  state.fullHeight = bitmap.height;
  state.scale = Math.min(1, PREVIEW_SIDE / Math.max(bitmap.width, bitmap.height));
  const w = Math.max(1, Math.round(bitmap.width * state.scale));
  const h = Math.max(1, Math.round(bitmap.height * state.scale));
  state.small = document.createElement("canvas");
  state.small.width = w;
  state.small.height = h;
  state.small.getContext("2d").drawImage(bitmap, 0, 0, w, h);
  state.generation++;  // answers about the previous picture are dropped
  state.inspect = null;
  state.charBox = state.partBox = null;
  state.charEdited = false;
  $("hint").hidden = true;
  $("export").disabled = $("save").disabled = false;
  flag("overlay", "");
  flag("preview", "");
  draw();
  refresh(true, 0);
}

// ---- overlay -------------------------------------------------------------------------------------

function polygons(ctx, list) {
  for (const polygon of list) {
    ctx.beginPath();
    polygon.forEach(([x, y], i) => (i ? ctx.lineTo(x + 0.5, y + 0.5) : ctx.moveTo(x + 0.5, y + 0.5)));
    ctx.closePath();
    ctx.stroke();
  }
}

function box(ctx, r, colour, dashed) {
  if (!r) return;
  ctx.strokeStyle = colour;
  ctx.setLineDash(dashed ? [6, 4] : []);
  ctx.strokeRect(r[0] + 0.5, r[1] + 0.5, r[2], r[3]);
  ctx.setLineDash([]);
  ctx.fillStyle = colour;
  ctx.fillRect(r[0] + r[2] - 5, r[1] + r[3] - 5, 10, 10);  // the corner that resizes
}

function draw() {
  const canvas = $("overlay");
  if (!state.small) return;
  canvas.width = state.small.width;
  canvas.height = state.small.height;
  const ctx = canvas.getContext("2d");
  ctx.drawImage(state.small, 0, 0);
  const found = state.inspect;
  ctx.lineWidth = 2;
  if (found) {
    ctx.strokeStyle = "#30e060";
    polygons(ctx, found.matte.outline);
    ctx.strokeStyle = "#ffb020";
    polygons(ctx, found.part.outline);
    if (found.face) {
      ctx.strokeStyle = "#30e0e0";
      ctx.lineWidth = 1;
      const f = found.face.box;
      ctx.strokeRect(f[0] + 0.5, f[1] + 0.5, f[2], f[3]);
      ctx.fillStyle = "#ff4040";
      for (const [x, y] of found.face.landmarks) ctx.fillRect(x - 1, y - 1, 3, 3);
      ctx.lineWidth = 2;
    }
  }
  box(ctx, state.charBox, "#4090ff", true);
  box(ctx, state.partBox, "#ffb020", false);
}

function describe(found) {
  const face = found.face ? "a face with " + found.face.landmarks.length + " landmarks" : "no face";
  return "matte: " + found.matte.source + "; part: " + found.part.kind + " (" + found.part.reason +
         "); " + face + "; " + found.anchors + " anchors";
}

// ---- dragging the boxes --------------------------------------------------------------------------

function canvasPoint(event) {
  const canvas = $("overlay");
  const r = canvas.getBoundingClientRect();
  return [(event.clientX - r.left) * canvas.width / r.width, (event.clientY - r.top) * canvas.height / r.height];
}

function hit(r, [x, y]) {
  if (!r) return null;
  if (Math.abs(x - (r[0] + r[2])) <= 8 && Math.abs(y - (r[1] + r[3])) <= 8) return "resize";
  if (x >= r[0] && x <= r[0] + r[2] && y >= r[1] && y <= r[1] + r[3]) return "move";
  return null;
}

function startDrag(event) {
  if (!state.small) return;
  const p = canvasPoint(event);
  for (const which of ["partBox", "charBox"]) {
    const how = hit(state[which], p);
    if (how) {
      state.drag = { which, how, from: p, start: state[which].slice() };
      $("overlay").setPointerCapture(event.pointerId);
      return;
    }
  }
}

function moveDrag(event) {
  const d = state.drag;
  if (!d) return;
  const p = canvasPoint(event);
  const dx = p[0] - d.from[0], dy = p[1] - d.from[1];
  const r = d.start.slice();
  const W = state.small.width, H = state.small.height;
  if (d.how === "move") {
    r[0] = Math.min(Math.max(0, r[0] + dx), W - r[2]);
    r[1] = Math.min(Math.max(0, r[1] + dy), H - r[3]);
  } else {
    r[2] = Math.min(Math.max(8, r[2] + dx), W - r[0]);
    r[3] = Math.min(Math.max(8, r[3] + dy), H - r[1]);
  }
  state[d.which] = r.map(Math.round);
  draw();
}

function endDrag() {
  const d = state.drag;
  if (!d) return;
  state.drag = null;
  if (d.which === "partBox") $("part").value = "rect";
  else state.charEdited = true;
  refresh(true);
}

// ---- preview -----------------------------------------------------------------------------------

// Asks again for the overlay (when `reinspect`) and the preview, `delay` ms after the last change.
function refresh(reinspect, delay = 250) {
  if (!state.small) return;
  state.reinspect = state.reinspect || reinspect;
  clearTimeout(state.timer);
  state.timer = setTimeout(run, delay);
}

// One refresh at a time: changes made meanwhile are sent together once it has ended, so that a
// slider dragged across its range does not fill the server's queue.
async function run() {
  if (state.running) {
    state.pending = true;
    return;
  }
  state.running = true;
  try {
    await refreshNow();
  } finally {
    state.running = false;
  }
  if (state.pending) {
    state.pending = false;
    run();
  }
}

async function refreshNow() {
  const generation = ++state.generation;
  const reinspect = state.reinspect;
  state.reinspect = false;
  const shown = $("preview-state");
  try {
    if (reinspect) {
      shown.textContent = "Looking at the picture…";
      const found = await (await post("/api/inspect", await form(false))).json();
      if (generation !== state.generation) return;
      state.inspect = found;
      if (!state.charEdited) state.charBox = found.matte.box;
      if ($("part").value !== "rect" || !state.partBox) state.partBox = found.part.box;
      $("found").textContent = describe(found);
      draw();
      flag("overlay", "ready");
    }
    shown.textContent = "Rendering the preview…";
    const started = performance.now();
    const f = await form(false);
    f.append("format", "gif");
    const blob = await (await post("/api/animate", f)).blob();
    if (generation !== state.generation) return;
    const old = $("preview").src;
    $("preview").src = URL.createObjectURL(blob);
    if (old) URL.revokeObjectURL(old);
    shown.textContent = "Preview " + state.small.width + "×" + state.small.height + ", " +
                        ((performance.now() - started) / 1000).toFixed(1) + " s";
    flag("preview", "ready");
  } catch (e) {
    if (generation !== state.generation) return;
    shown.textContent = e.message;
    flag("preview", "error");
    if (reinspect) flag("overlay", "error");
  }
}

// ---- export and settings -------------------------------------------------------------------------

function download(blob, name) {
  const a = $("download");
  if (a.href) URL.revokeObjectURL(a.href);
  a.href = URL.createObjectURL(blob);
  a.download = name;
  a.textContent = "Download " + name + " (" + Math.ceil(blob.size / 1024) + " KiB)";
  a.hidden = false;
  a.click();
}

async function exportFull() {
  const format = $("format").value;
  const shown = $("export-state");
  $("export").disabled = true;
  flag("export", "running");
  try {
    const f = await form(true);
    f.append("format", format);
    const response = await fetch("/api/jobs", { method: "POST", body: f });
    if (response.status !== 202) throw new Error(await errorOf(response));
    const { id } = await response.json();
    for (;;) {
      const s = await (await fetch("/api/jobs/" + id)).json();
      $("bar").value = s.progress;
      shown.textContent = s.stage ? s.stage + (s.total ? " " + s.done + "/" + s.total : "…") : s.state + "…";
      if (s.state !== "queued" && s.state !== "running") break;
      await sleep(200);
    }
    const result = await fetch("/api/jobs/" + id + "/result");
    if (!result.ok) throw new Error(await errorOf(result));
    const stem = (state.file.name || "picture").replace(/\.[^.]*$/, "");
    download(await result.blob(), stem + "." + format);
    shown.textContent = "Done: " + state.fullWidth + "×" + state.fullHeight + " " + format.toUpperCase();
    flag("export", "done");
  } catch (e) {
    shown.textContent = e.message;
    flag("export", "error");
  } finally {
    $("export").disabled = false;
  }
}

// The full --save-config file of these settings (the server fills in every other key).
async function saveSettings() {
  const f = new FormData();
  f.append("config", JSON.stringify(config(true)));
  try {
    const text = await (await post("/api/config", f)).text();
    download(new Blob([text], { type: "application/json" }), "settings.json");
    $("export-state").textContent = useSecond()
      ? "Saved; add --second-pose with the second picture on the command line."
      : "Saved: charanim animate PICTURE --config settings.json -o out." + $("format").value;
  } catch (e) {
    $("export-state").textContent = e.message;
  }
}

// ---- wiring --------------------------------------------------------------------------------------

function wire() {
  $("file").addEventListener("change", () => $("file").files[0] && openPicture($("file").files[0]));
  const drop = $("drop");
  drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    drop.classList.remove("over");
    if (e.dataTransfer.files[0]) openPicture(e.dataTransfer.files[0]);
  });
  const canvas = $("overlay");
  canvas.addEventListener("pointerdown", startDrag);
  canvas.addEventListener("pointermove", moveDrag);
  canvas.addEventListener("pointerup", endDrag);
  for (const id of ["frames", "fps", "hold"]) {
    const out = document.querySelector("output[for=" + id + "]");
    const show = () => (out.textContent = $(id).value);
    show();
    $(id).addEventListener("input", () => { show(); refresh(false); });
  }
  for (const id of ["loop", "easing"]) $(id).addEventListener("change", () => refresh(false));
  $("part").addEventListener("change", () => refresh(true, 0));
  for (const radio of document.querySelectorAll("input[name=motion]")) {
    radio.addEventListener("change", () => {
      $("second").disabled = !useSecond();
      if (!useSecond() || state.second) refresh(true, 0);
    });
  }
  $("second").addEventListener("change", () => {
    state.second = $("second").files[0] || null;
    refresh(true, 0);
  });
  $("export").addEventListener("click", exportFull);
  $("save").addEventListener("click", saveSettings);
  fetch("/api/health").then((r) => r.json()).then((h) => ($("version").textContent = "v" + h.version));
}

wire();
