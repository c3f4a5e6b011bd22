// The dashboard page: plain ES module, no build step. Everything it shows comes from the HTTP API and
// the two WebSockets of armsight.web.server.
const token = new URLSearchParams(location.search).get("token");
const headers = token ? { "X-Armsight-Token": token } : {};
const wsUrl = (path, params = {}) => {
  const q = new URLSearchParams(params);
  if (token) q.set("token", token);
  return `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}${path}?${q}`;
};
const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, text = "") => {
  const e = document.createElement(tag);
  Object.assign(e, attrs);
  if (text) e.textContent = text;
  return e;
};

// ------------------------------------------------------------------ live image
let imageSocket = null;
let frames = 0;
let lastUrl = null;
let simTime = null;
let currentTopic = null;
let lastState = null;
const latencies = []; // ms from a frame's publication to its arrival here, the latest 300
// for tests, the bench and the curious: frames received so far, the run's clock as last streamed, latencies,
// the latest state snapshot
window.armsight = {
  framesReceived: () => frames, simTime: () => simTime, latencies: () => latencies.slice(),
  state: () => lastState,
};

function showTopic(name) {
  if (imageSocket) imageSocket.close();
  currentTopic = name;
  if (!name) return;
  imageSocket = new WebSocket(wsUrl("/ws/image", { topic: name, stamps: "1" }));
  imageSocket.binaryType = "blob";
  let stamp = null;
  imageSocket.onmessage = (ev) => {
    if (typeof ev.data === "string") { stamp = JSON.parse(ev.data); return; }
    const now = performance.timeOrigin + performance.now();
    if (stamp) {
      latencies.push(now - stamp.published * 1000);
      if (latencies.length > 300) latencies.shift();
      stamp = null;
    }
    frames += 1;
    const url = URL.createObjectURL(ev.data);
    $("frame").src = url;
    if (lastUrl) URL.revokeObjectURL(lastUrl);
    lastUrl = url;
  };
}

const median = (xs) => {
  if (!xs.length) return null;
  const v = xs.slice().sort((a, b) => a - b);
  return v[Math.floor(v.length / 2)];
};

let fpsMark = { t: performance.now(), n: 0 };
setInterval(() => {
  const now = performance.now();
  const fps = ((frames - fpsMark.n) * 1000) / (now - fpsMark.t);
  fpsMark = { t: now, n: frames };
  $("fps").textContent = `${fps.toFixed(1)} fps`;
  const p50 = median(latencies.slice(-30));
  $("latency").textContent = p50 === null ? "" : `latency ${p50.toFixed(0)} ms`;
}, 1000);

// ------------------------------------------------------------------ services
async function callService(name, body, reply) {
  reply.textContent = "...";
  reply.classList.remove("fail");
  try {
    const r = await fetch(`/api/services${name}`, {
      method: "POST", headers: { ...headers, "Content-Type": "application/json" }, body: JSON.stringify(body),
    });
    const data = await r.json();
    if (!r.ok) throw new Error(data.detail || r.statusText);
    const res = data.response;
    reply.textContent = `${res.success === false ? "refused" : "ok"}${res.message ? ": " + res.message : ""}`;
    if (res.success === false) reply.classList.add("fail");
    return res;
  } catch (err) {
    reply.textContent = String(err.message || err);
    reply.classList.add("fail");
    return null;
  }
}

function serviceControl(srv, labels) {
  const row = el("div", { className: "service" });
  row.dataset.service = srv.name;
  row.append(el("span", { className: "name" }, srv.name));
  const reply = el("span", { className: "reply" });
  if (srv.type === "std_srvs/srv/Trigger") {
    const b = el("button", { type: "button" }, srv.name.split("/").pop());
    b.onclick = () => callService(srv.name, {}, reply);
    row.append(b);
  } else if (srv.type === "std_srvs/srv/SetBool") {
    const box = el("input", { type: "checkbox", checked: true });
    box.onchange = () => callService(srv.name, { data: box.checked }, reply);
    row.append(box);
  } else if (srv.type === "armsight_msgs/srv/SetStringList" && srv.name.endsWith("/set_roi")) {
    const input = el("input", { type: "text", placeholder: "X,Y,W,H (or drag on the image)", size: 22 });
    const b = el("button", { type: "button" }, "set");
    b.onclick = () => callService(srv.name, { data: [input.value.trim()] }, reply);
    row.append(input, b);
  } else if (srv.type === "armsight_msgs/srv/SetStringList" && !labels.length) {
    const input = el("input", { type: "text", placeholder: "a,b,c", size: 22 });
    const b = el("button", { type: "button" }, "set");
    b.onclick = () => callService(srv.name, { data: input.value.split(",").map((v) => v.trim()).filter(Boolean) }, reply);
    row.append(input, b);
  } else if (srv.type === "armsight_msgs/srv/SetStringList") {
    const picks = labels.map((label) => {
      const box = el("input", { type: "checkbox", checked: true, value: label });
      const lab = el("label", {}, "");
      lab.append(box, document.createTextNode(label));
      row.append(lab);
      return box;
    });
    const b = el("button", { type: "button" }, "set");
    b.onclick = () => callService(srv.name, { data: picks.filter((p) => p.checked).map((p) => p.value) }, reply);
    row.append(b);
  } else {
    const input = el("input", { type: "text", placeholder: "{JSON request}", size: 24 });
    const b = el("button", { type: "button" }, "call");
    b.onclick = () => {
      let body;
      try { body = input.value.trim() ? JSON.parse(input.value) : {}; } catch (err) {
        reply.textContent = "not JSON"; reply.classList.add("fail"); return;
      }
      callService(srv.name, body, reply);
    };
    row.append(input, b);
  }
  row.append(reply);
  return row;
}

// ------------------------------------------------------------------ state stream
function renderArm(arm) {
  const table = $("arm");
  table.replaceChildren();
  const js = arm.joint_states;
  if (js && js.name) {
    js.name.forEach((n, i) => {
      const tr = el("tr");
      tr.append(el("td", {}, n), el("td", {}, Number(js.position[i]).toFixed(3)));
      table.append(tr);
    });
  }
  const ss = arm.servo_states;
  if (ss && ss.servo_state) {
    const tr = el("tr");
    tr.append(el("td", {}, "pulses"), el("td", {}, ss.servo_state.map((s) => `${s.id}:${s.position}`).join(" ")));
    table.append(tr);
  }
  const tp = arm.tool_pose;
  if (tp) {
    const p = tp.position.map((v) => (v * 1000).toFixed(1)).join(", ");
    for (const [k, v] of [["tool (mm)", p],
      ["tool pitch/roll/yaw", `${tp.pitch_deg} / ${tp.roll_deg} / ${tp.yaw_deg} deg`]]) {
      const tr = el("tr");
      tr.append(el("td", {}, k), el("td", {}, v));
      tr.className = "tool";
      table.append(tr);
    }
  }
}

function append(list, text, cls = "") {
  const li = el("li", { className: cls }, text);
  list.append(li);
  while (list.children.length > 300) list.firstChild.remove();
  list.parentElement.scrollTop = list.parentElement.scrollHeight;
}

function openState() {
  const ws = new WebSocket(wsUrl("/ws/state"));
  ws.onopen = () => { $("conn").textContent = "live"; $("conn").className = "ok"; };
  ws.onclose = () => { $("conn").textContent = "disconnected"; $("conn").className = "bad"; };
  ws.onmessage = (ev) => {
    const s = JSON.parse(ev.data);
    lastState = s;
    simTime = s.t;
    if (s.tracking_error && s.tracking_error.length) addErrors(s.tracking_error);
    if (s.timeline) renderTimeline(s.timeline, s.t);
    if (s.sim) renderSim(s.sim);
    $("clock").textContent = `t = ${s.t.toFixed(2)} s`;
    renderArm(s.arm || {});
    if (s.app && s.app.name) {
      $("app-name").textContent = s.app.name;
      $("app-state").textContent = JSON.stringify({ state: s.app.state, events: s.app.event_counts }, null, 1);
    }
    for (const e of s.events) {
      const { t, app, ...rest } = e;
      append($("event-list"), `${t.toFixed(2)}  ${JSON.stringify(rest)}`);
    }
    for (const r of s.logs) append($("log-list"), `[${r.level}] ${r.stamp.toFixed(2)} ${r.node}: ${r.message}`, r.level);
  };
}

// ------------------------------------------------------------------ start
async function start() {
  const r = await fetch("/api/graph", { headers });
  if (!r.ok) { $("conn").textContent = `refused (${r.status})`; $("conn").className = "bad"; return; }
  const g = await r.json();
  const select = $("topic");
  const images = g.topics.filter((t) => t.type === "sensor_msgs/msg/Image").map((t) => t.name);
  for (const name of images) select.append(el("option", { value: name }, name));
  select.onchange = () => showTopic(select.value);
  const preferred = images.find((n) => n === "/depth_cam/rgb/image_raw") || images[0];
  if (preferred) { select.value = preferred; showTopic(preferred); }
  const box = $("services");
  for (const srv of g.services) box.append(serviceControl(srv, g.labels || []));
  rawTopic = images.includes("/depth_cam/rgb/image_raw") ? "/depth_cam/rgb/image_raw" : preferred;
  const roi = g.services.find((srv) => srv.name.endsWith("/set_roi"));
  const modes = $("drag-mode");
  if (roi) modes.append(el("option", { value: `roi:${roi.name}` }, "select the KCF target"));
  if ((g.features || {}).lab_config && await startTuner()) modes.append(el("option", { value: "sample" }, "sample a colour"));
  $("drag-mode-label").hidden = modes.options.length === 0;
  setupDrag();
  setupSim();
  openState();
}

// ------------------------------------------------------------------ drag a box on the image
let rawTopic = null;

function setupDrag() {
  const img = $("frame");
  const canvas = $("overlay");
  const fit = () => { canvas.width = img.clientWidth; canvas.height = img.clientHeight; };
  img.addEventListener("load", () => { if (canvas.width !== img.clientWidth) fit(); });
  window.addEventListener("resize", fit);
  let start = null;
  const at = (ev) => {
    const r = canvas.getBoundingClientRect();
    return [ev.clientX - r.left, ev.clientY - r.top];
  };
  const draw = (a, b) => {
    const g = canvas.getContext("2d");
    g.clearRect(0, 0, canvas.width, canvas.height);
    if (!a) return;
    g.strokeStyle = "#00e5ff"; g.lineWidth = 2;
    g.strokeRect(Math.min(a[0], b[0]), Math.min(a[1], b[1]), Math.abs(b[0] - a[0]), Math.abs(b[1] - a[1]));
  };
  canvas.addEventListener("mousedown", (ev) => { start = at(ev); ev.preventDefault(); });
  canvas.addEventListener("mousemove", (ev) => { if (start) draw(start, at(ev)); });
  canvas.addEventListener("mouseup", (ev) => {
    if (!start) return;
    const end = at(ev);
    const a = start;
    start = null;
    setTimeout(() => draw(null), 800);
    // display pixels -> image pixels
    const sx = img.naturalWidth / img.clientWidth, sy = img.naturalHeight / img.clientHeight;
    let box = [Math.min(a[0], end[0]) * sx, Math.min(a[1], end[1]) * sy,
      Math.abs(end[0] - a[0]) * sx, Math.abs(end[1] - a[1]) * sy].map(Math.round);
    onDragged(box);
  });
}

async function onDragged(box) {
  const mode = $("drag-mode").value;
  const reply = $("drag-reply");
  if (mode.startsWith("roi:")) {
    if (box[2] < 8 || box[3] < 8) { reply.textContent = "drag a box of at least 8x8 px"; return; }
    await callService(mode.slice(4), { data: [box.join(",")] }, reply);
  } else if (mode === "sample") {
    if (box[2] < 3 || box[3] < 3) box = [box[0] - 4, box[1] - 4, 9, 9]; // a click: the pixels around it
    await sampleColour(box, reply);
  }
}

// ------------------------------------------------------------------ LAB tuner
let lab = null; // {path, colors: {name: {min, max}}}
let maskSocket = null;
const CHANNELS = ["L", "a", "b"];

async function api(method, path, body) {
  const r = await fetch(path, {
    method, headers: { ...headers, "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  const data = await r.json();
  if (!r.ok) throw new Error(data.detail || r.statusText);
  return data;
}

async function startTuner() {
  try { lab = await api("GET", "/api/lab_config"); } catch (err) { return false; }
  $("tuner").hidden = false;
  const select = $("lab-color");
  for (const name of Object.keys(lab.colors)) select.append(el("option", { value: name }, name));
  select.onchange = () => setSliders(lab.colors[select.value]);
  const box = $("lab-sliders");
  for (const ch of CHANNELS) {
    const row = el("div", { className: "slider" });
    row.append(el("span", {}, ch));
    for (const side of ["min", "max"]) {
      const input = el("input", { type: "range", min: 0, max: 255, step: 1, id: `lab-${ch}-${side}` });
      const out = el("span", { id: `lab-${ch}-${side}-v` });
      input.oninput = () => { out.textContent = input.value; sendRange(); };
      row.append(input, out);
    }
    box.append(row);
  }
  $("lab-path").textContent = `saves to ${lab.path}`;
  setSliders(lab.colors[select.value]);
  $("tuner").addEventListener("toggle", () => openMask($("tuner").open));
  $("lab-save").onclick = saveLab;
  $("lab-revert").onclick = () => setSliders(lab.colors[select.value]);
  return true;
}

function sliderRange() {
  const get = (ch, side) => Number($(`lab-${ch}-${side}`).value);
  return { min: CHANNELS.map((c) => get(c, "min")), max: CHANNELS.map((c) => get(c, "max")) };
}

function setSliders(range) {
  CHANNELS.forEach((ch, i) => {
    for (const side of ["min", "max"]) {
      $(`lab-${ch}-${side}`).value = range[side][i];
      $(`lab-${ch}-${side}-v`).textContent = range[side][i];
    }
  });
  sendRange();
}

function sendRange() {
  if (maskSocket && maskSocket.readyState === WebSocket.OPEN) maskSocket.send(JSON.stringify(sliderRange()));
}

let maskUrl = null;
let masks = 0;
window.armsight.masksReceived = () => masks;
function openMask(on) {
  $("mask-box").hidden = !on;
  if (maskSocket) { maskSocket.close(); maskSocket = null; }
  if (!on) return;
  maskSocket = new WebSocket(wsUrl("/ws/mask", { topic: rawTopic || currentTopic }));
  maskSocket.binaryType = "blob";
  maskSocket.onopen = sendRange;
  maskSocket.onmessage = (ev) => {
    if (typeof ev.data === "string") { $("lab-reply").textContent = JSON.parse(ev.data).error; return; }
    masks += 1;
    const url = URL.createObjectURL(ev.data);
    $("mask").src = url;
    if (maskUrl) URL.revokeObjectURL(maskUrl);
    maskUrl = url;
  };
}

async function sampleColour(box, reply) {
  try {
    const r = await api("POST", "/api/lab_config/sample", { topic: rawTopic || currentTopic, box });
    $("tuner").open = true;
    setSliders(r);
    reply.textContent = `proposed from ${r.pixels} px: min ${r.min} max ${r.max}`;
    reply.classList.remove("fail");
  } catch (err) { reply.textContent = String(err.message || err); reply.classList.add("fail"); }
}

async function saveLab() {
  const reply = $("lab-reply");
  const name = $("lab-color").value;
  reply.textContent = "...";
  reply.classList.remove("fail");
  try {
    const r = await api("PUT", "/api/lab_config", { colors: { [name]: sliderRange() } });
    lab = r;
    reply.textContent = `saved ${r.path}${r.backup ? ` (old file kept as ${r.backup})` : ""}; ` +
      (r.applied ? "the app uses it now" : "this app reads no LAB thresholds");
  } catch (err) { reply.textContent = String(err.message || err); reply.classList.add("fail"); }
}

// ------------------------------------------------------------------ plots
const errorPoints = []; // [t, px | null], the latest 30 s
window.armsight.trackingErrors = () => errorPoints.slice();
function addErrors(points) {
  for (const p of points) errorPoints.push(p);
  const last = errorPoints.length ? errorPoints[errorPoints.length - 1][0] : 0;
  while (errorPoints.length && errorPoints[0][0] < last - 30) errorPoints.shift();
  $("error-plot-box").hidden = false;
  const c = $("error-plot"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const seen = errorPoints.filter((p) => p[1] !== null).map((p) => p[1]);
  const top = Math.max(50, ...seen) * 1.1, t0 = last - 30;
  const X = (t) => 30 + ((t - t0) / 30) * (c.width - 40), Y = (v) => c.height - 15 - (v / top) * (c.height - 25);
  g.strokeStyle = "#ccc"; g.fillStyle = "#555"; g.font = "10px sans-serif";
  for (const v of [0, top / 2]) { g.beginPath(); g.moveTo(30, Y(v)); g.lineTo(c.width - 10, Y(v)); g.stroke(); g.fillText(v.toFixed(0), 2, Y(v) + 3); }
  g.strokeStyle = "#1d3557"; g.lineWidth = 1.5; g.beginPath();
  let pen = false;
  for (const [t, v] of errorPoints) {
    if (v === null) { pen = false; g.fillStyle = "#e63946"; g.fillRect(X(t), c.height - 12, 1, 6); continue; }
    if (pen) g.lineTo(X(t), Y(v)); else g.moveTo(X(t), Y(v));
    pen = true;
  }
  g.stroke();
  const now = seen.length ? seen[seen.length - 1] : null;
  g.fillStyle = "#1b1f24"; g.fillText(now === null ? "lost" : `${now.toFixed(1)} px`, c.width - 60, 12);
}

const fmt = (v) => (v === null || v === undefined ? "" : Number(v).toFixed(2));
function renderTimeline(rows, now) {
  $("timeline-box").hidden = false;
  const c = $("timeline-plot"), g = c.getContext("2d");
  c.height = 14 * rows.length + 20;
  g.clearRect(0, 0, c.width, c.height);
  const end = Math.max(now, 1), X = (t) => 60 + (t / end) * (c.width - 70);
  g.font = "10px sans-serif";
  rows.forEach((r, i) => {
    const y = 4 + i * 14;
    g.fillStyle = "#1b1f24"; g.fillText(`${r.block} ${r.label}`, 2, y + 9);
    if (r.seen !== null && r.picked !== null) { g.fillStyle = "#bbb"; g.fillRect(X(r.seen), y, X(r.picked) - X(r.seen), 10); }
    if (r.picked !== null) {
      const stop = r.placed ?? r.skipped ?? now;
      g.fillStyle = r.result === "placed" ? "#2a9d8f" : r.result === "skipped" ? "#e63946" : "#f4a261";
      g.fillRect(X(r.picked), y, Math.max(1, X(stop) - X(r.picked)), 10);
    }
  });
  g.fillStyle = "#555"; g.fillText(`0 .. ${end.toFixed(1)} s (grey: seen to picked; green: picked to placed)`, 60, c.height - 3);
  const table = $("timeline");
  table.replaceChildren();
  const head = el("tr");
  for (const h of ["block", "label", "seen", "picked", "placed", "wait s", "pick+place s", "result"]) head.append(el("th", {}, h));
  table.append(head);
  for (const r of rows) {
    const tr = el("tr");
    for (const v of [r.block, r.label, fmt(r.seen), fmt(r.picked), fmt(r.placed ?? r.skipped), fmt(r.wait_s),
      fmt(r.pick_place_s), r.result + (r.reason ? `: ${r.reason}` : "")]) tr.append(el("td", {}, String(v)));
    table.append(tr);
  }
}

// ------------------------------------------------------------------ simulator
let simPaused = false;
function setupSim() {
  const reply = $("sim-reply");
  const run = async (path, body) => {
    reply.textContent = "...";
    reply.classList.remove("fail");
    try { renderSim(await api("POST", path, body)); reply.textContent = "ok"; } catch (err) {
      reply.textContent = String(err.message || err); reply.classList.add("fail");
    }
  };
  $("sim-pause").onclick = () => run(simPaused ? "/api/sim/resume" : "/api/sim/pause");
  $("sim-scene").onclick = () => run("/api/sim/scene", { seed: Number($("sim-seed").value) });
  $("sim-path-set").onclick = () => {
    const body = { path: $("sim-path").value };
    if ($("sim-speed").value !== "") body.speed = Number($("sim-speed").value);
    if ($("sim-radius").value !== "") body.radius = Number($("sim-radius").value);
    run("/api/sim/path", body);
  };
}

let pathShown = null;
function renderSim(sim) {
  $("sim").hidden = false;
  simPaused = sim.paused;
  $("sim-pause").textContent = sim.paused ? "resume" : "pause";
  const p = sim.path;
  if (!p) return;
  $("sim-path-row").hidden = false;
  const c = $("path-plot");
  c.hidden = false;
  const key = JSON.stringify([p.kind, p.speed, p.radius]);
  if (pathShown !== key) {
    pathShown = key;
    $("sim-path").value = p.kind; $("sim-speed").value = p.speed; $("sim-radius").value = p.radius;
  }
  const g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  const xs = p.points.map((q) => q[0]), ys = p.points.map((q) => q[1]);
  const cx = (Math.min(...xs) + Math.max(...xs)) / 2, cy = (Math.min(...ys) + Math.max(...ys)) / 2;
  const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys), 0.01) * 1.3;
  const s = Math.min(c.width, c.height) / span;
  // seen from above, the arm's base behind the view: world x up the canvas, world y to the left
  const P = p.plane === "table" ? (a, b) => [c.width / 2 - (b - cy) * s, c.height / 2 - (a - cx) * s]
    : (a, b) => [c.width / 2 - (a - cx) * s, c.height / 2 - (b - cy) * s]; // facing the arm: y across, z up
  g.strokeStyle = "#1d3557"; g.beginPath();
  p.points.forEach((q, i) => { const [u, v] = P(q[0], q[1]); if (i) g.lineTo(u, v); else g.moveTo(u, v); });
  g.stroke();
  if (p.target) {
    const [u, v] = P(p.target[0], p.target[1]);
    g.fillStyle = "#e63946"; g.beginPath(); g.arc(u, v, 5, 0, 2 * Math.PI); g.fill();
  }
  g.fillStyle = "#555"; g.font = "10px sans-serif";
  g.fillText(`${p.kind} ${p.speed} m/s, ${p.radius} m`, 4, 12);
}

start();
