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
// for tests and the curious: frames received so far, and the run's clock as last streamed
window.armsight = { framesReceived: () => frames, simTime: () => simTime };

function showTopic(name) {
  if (imageSocket) imageSocket.close();
  if (!name) return;
  imageSocket = new WebSocket(wsUrl("/ws/image", { topic: name }));
  imageSocket.binaryType = "blob";
  imageSocket.onmessage = (ev) => {
    frames += 1;
    const url = URL.createObjectURL(ev.data);
    $("frame").src = url;
    if (lastUrl) URL.revokeObjectURL(lastUrl);
    lastUrl = url;
  };
}

let fpsMark = { t: performance.now(), n: 0 };
setInterval(() => {
  const now = performance.now();
  const fps = ((frames - fpsMark.n) * 1000) / (now - fpsMark.t);
  fpsMark = { t: now, n: frames };
  $("fps").textContent = `${fps.toFixed(1)} fps`;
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
    simTime = s.t;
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
  openState();
}
start();
