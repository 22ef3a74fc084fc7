// SPDX-License-Identifier: Apache-2.0
// The strainflow view page: a foxglove.websocket.v1 client of the view
// sink, drawing the arm (three.js, or a 2-D canvas where WebGL is missing),
// strip charts (uPlot) and the per-node statistics. Plain ES modules, no
// bundler; every library is served by the view itself.
import uPlot from "uplot";

const $ = (id) => document.getElementById(id);
const state = {
  messages: 0, drops: 0, channels: new Map(), subs: new Map(), arm: null, eecp: null,
  trail: [], strainNames: [], joints: [], series: { strain: [], defl: [], joints: [] }, lastStats: null,
  rates: new Map(),
};
window.strainflowView = state;  // for tests and the curious: what the page has received

// ---- the protocol -------------------------------------------------------
function connect() {
  const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/`;
  const ws = new WebSocket(url, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  const decoder = new TextDecoder();
  ws.onmessage = (ev) => {
    if (typeof ev.data === "string") return onText(ws, JSON.parse(ev.data));
    const view = new DataView(ev.data);
    if (view.getUint8(0) !== 1) return;  // only Message Data is expected
    const sub = view.getUint32(1, true);
    const topic = state.subs.get(sub);
    if (!topic) return;
    state.messages++;
    onMessage(topic, JSON.parse(decoder.decode(new Uint8Array(ev.data, 13))));
  };
  ws.onclose = () => {
    $("server").textContent = "disconnected; retrying…";
    state.subs.clear();
    setTimeout(connect, 1000);
  };
}

function onText(ws, m) {
  if (m.op === "serverInfo") {
    $("server").textContent = m.name;
  } else if (m.op === "advertise") {
    const subscriptions = [];
    for (const c of m.channels) {
      state.channels.set(c.id, c);
      const id = subscriptions.length + 1;
      state.subs.set(id, c.topic);
      subscriptions.push({ id, channelId: c.id });
      if (c.topic === "/strains") setStrainNames(JSON.parse(c.schema));
      if (c.topic === "/joints") setJoints(JSON.parse(c.schema));
    }
    ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
  } else if (m.op === "status") {
    if (m.id === "strainflow.dropped") state.drops = m.dropped;
    $("status-line").textContent = m.message;
  }
}

function onMessage(topic, m) {
  if (topic === "/eecp") onEecp(m);
  else if (topic === "/arm") onArm(m);
  else if (topic === "/strains") pushSeries("strain", m, (s) => state.strainNames.map((n) => s[n]));
  else if (topic === "/joints") pushSeries("joints", m, (s) => state.joints.map((j) => (s[j.name] ?? null) * j.scale));
  else if (topic === "/stats") onStats(m);
}

// ---- numbers ------------------------------------------------------------
const fmt = (v, k, d) => (v === null || v === undefined ? "-" : (v * k).toFixed(d));
function onEecp(m) {
  state.eecp = m;
  $("eecp-seq").textContent = m.seq;
  for (const c of ["x", "y", "z"]) $(`eecp-${c}`).textContent = fmt(m[c], 1, 6);
  for (const c of ["dx", "dy", "dz"]) $(`eecp-${c}`).textContent = fmt(m[c], 1e3, 4);
  for (const c of ["rx", "ry", "rz"]) $(`eecp-${c}`).textContent = fmt(m[c], 1e3, 4);
  for (const s of m.scans) state.trail.push([s.x, s.y, s.z, s.dx, s.dy, s.dz]);
  if (state.trail.length > 400) state.trail.splice(0, state.trail.length - 400);
  pushSeries("defl", m, (s) => [s.dx * 1e3, s.dy * 1e3, s.dz * 1e3]);
}

function onStats(m) {
  $("run-state").textContent = m.state;
  const body = $("stats").querySelector("tbody");
  const rows = [];
  for (const n of m.nodes) {
    const prev = state.rates.get(n.name);
    let rate = "-";
    if (prev && m.elapsed_s > prev.t) rate = ((n.scans_out - prev.out) / (m.elapsed_s - prev.t)).toFixed(0);
    state.rates.set(n.name, { t: m.elapsed_s, out: n.scans_out });
    const q = n.queue_capacity ? `${n.queue_depth}/${n.queue_capacity}` : "-";
    const cells = [n.name, n.plugin, rate, n.scans_in, n.scans_out, n.dropped_scans,
      n.kind === "sink" ? n.gap_scans : "-", (n.lat_p50_ns / 1e3).toFixed(0), (n.lat_p99_ns / 1e3).toFixed(0), q,
      `${(100 * n.busy_fraction).toFixed(1)}%`];
    rows.push(`<tr data-node="${n.name}">${cells.map((c) => `<td>${String(c).replace(/</g, "&lt;")}</td>`).join("")}</tr>`);
  }
  body.innerHTML = rows.join("");
  state.lastStats = m;
  $("msg-count").textContent = state.messages;
  $("drops").textContent = state.drops;
}

// ---- strip charts -------------------------------------------------------
const charts = {};
function makeChart(key, el, title, labels, unit) {
  const opts = {
    title, width: el.clientWidth || 500, height: 170,
    scales: { x: { time: false } },
    axes: [{ label: "t since the page connected, s" }, { label: unit }],
    series: [{}, ...labels.map((l, i) => ({ label: l, stroke: `hsl(${(i * 67) % 360} 70% 45%)`, width: 1 }))],
  };
  if (charts[key]) charts[key].destroy();
  charts[key] = new uPlot(opts, [[], ...labels.map(() => [])], el);
  state.series[key] = [[], ...labels.map(() => [])];
}
function pushSeries(key, m, values) {
  const data = state.series[key];
  if (!data.length) return;
  for (const s of m.scans) {
    if (state.t0 === undefined) state.t0 = s.t;
    data[0].push(s.t - state.t0);
    values(s).forEach((v, i) => data[i + 1] && data[i + 1].push(v ?? null));
  }
  const window = Number($("window").value);
  const t0 = data[0][data[0].length - 1] - window;
  let cut = 0;
  while (cut < data[0].length && data[0][cut] < t0) cut++;
  if (cut) data.forEach((a) => a.splice(0, cut));
}
const fieldsOf = (schema) =>
  Object.keys(schema.properties).filter((k) => !["seq", "t", "flags", "timestamp", "scans"].includes(k));
// The arm's own joints, from the channel's schema: revolute in degrees, prismatic in mm.
function setJoints(schema) {
  state.joints = fieldsOf(schema).map((name) => {
    const m = schema.properties[name].description === "m";
    return { name, scale: m ? 1e3 : 180 / Math.PI, label: `${name}${m ? ", mm" : ""}` };
  });
  const angles = state.joints.some((j) => j.scale !== 1e3);
  makeChart("joints", $("chart-joints"), "joints", state.joints.map((j) => j.label), angles ? "deg" : "mm");
}
function onArm(m) {
  state.arm = m;
  if (!state.scaleSet) autoScale(m);
  const h = $("eecp-frame"), name = m.frame === "strainflow_G" ? "G" : m.frame;
  if (h.textContent !== name) h.textContent = name;
}
function setStrainNames(schema) {
  const names = fieldsOf(schema);
  const pick = $("strain-pick");
  pick.innerHTML = names.map((n, i) => `<option ${i < 4 ? "selected" : ""}>${n}</option>`).join("");
  pick.onchange = () => pickStrains();
  pickStrains();
}
function pickStrains() {
  state.strainNames = [...$("strain-pick").selectedOptions].map((o) => o.value);
  makeChart("strain", $("chart-strain"), "strains", state.strainNames, "microstrain");
}
makeChart("defl", $("chart-defl"), "EECP deflection", ["dx", "dy", "dz"], "mm");


// ---- the arm ------------------------------------------------------------
const canvas = $("arm");
const scaleOf = () => Number($("scale").value);
$("scale").oninput = () => { state.scaleSet = true; $("scale-out").textContent = $("scale").value; };
// Until the slider is moved: deflections magnified to a tenth of the arm's reach.
function autoScale(a) {
  const pts = armPoints(a);
  const reach = Math.max(...pts.map((p) => Math.hypot(p[0], p[1], p[2])));
  const defl = Math.max(...pts.map((p) => Math.hypot(p[3], p[4], p[5])));
  if (!(defl > 0) || !(reach > 0)) return;
  const k = Math.round(Math.min(2000, Math.max(1, (0.1 * reach) / defl)));
  if (Math.abs(k - scaleOf()) > 0.2 * k) { $("scale").value = k; $("scale-out").textContent = $("scale").value; }
}
const point = (p, k) => [p[0] + k * p[3], p[1] + k * p[4], p[2] + k * p[5]];
// Every link's points in turn, each after the first without its first (the joint it shares).
const armPoints = (a) => a.links.flatMap((l, i) => (i ? l.points.slice(1) : l.points));
// The joints between links, then the EECP.
const armJoints = (a) => [...a.links.slice(1).map((l) => l.points[0]), ...armPoints(a).slice(-1)];

let draw = null;
async function initThree() {
  const THREE = await import("three");
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  renderer.setClearColor(0xfbfbfd);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
  scene.add(new THREE.GridHelper(6, 12, 0xbbbbbb, 0xdddddd));
  // The arm's frame: three.js has y up; a frame with z up is turned -90 degrees about x.
  const frame = new THREE.Group();
  scene.add(frame);
  frame.add(new THREE.AxesHelper(0.5));
  const mkLine = (color, opacity) => {
    const l = new THREE.Line(new THREE.BufferGeometry(),
      new THREE.LineBasicMaterial({ color, transparent: opacity < 1, opacity }));
    frame.add(l);
    return l;
  };
  const ghost = mkLine(0x999999, 0.6), arm = mkLine(0x2266dd, 1);
  const trail = new THREE.Line(new THREE.BufferGeometry(), new THREE.LineBasicMaterial({ vertexColors: true }));
  frame.add(trail);
  const ball = (r, color) => {
    const m = new THREE.Mesh(new THREE.SphereGeometry(r, 16, 12), new THREE.MeshBasicMaterial({ color }));
    frame.add(m);
    return m;
  };
  const joints = [], eecp = ball(0.05, 0xdd3311);
  // A fresh geometry per frame, the old one disposed (its GPU buffers with it).
  const setLine = (line, pts) => {
    line.geometry.dispose();
    line.geometry = new THREE.BufferGeometry().setFromPoints(pts.map((p) => new THREE.Vector3(...p)));
  };
  $("renderer").textContent = "WebGL (three.js)";
  return () => {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    if (canvas.width !== w || canvas.height !== h) { renderer.setSize(w, h, false); camera.aspect = w / h; camera.updateProjectionMatrix(); }
    const a = state.arm;
    if (a) {
      const k = scaleOf(), pts = armPoints(a);
      setLine(arm, pts.map((p) => point(p, k)));
      setLine(ghost, pts.map((p) => point(p, 0)));
      ghost.visible = $("show-ghost").checked;
      frame.rotation.x = a.up === "z" ? -Math.PI / 2 : 0;
      const js = armJoints(a);
      while (joints.length < js.length - 1) joints.push(ball(0.04, 0x333333));
      joints.forEach((j, i) => { j.visible = i < js.length - 1; if (j.visible) j.position.set(...point(js[i], k)); });
      eecp.position.set(...point(js[js.length - 1], k));
      const tr = state.trail.map((p) => point(p, k));
      setLine(trail, tr);
      const colors = new Float32Array(tr.length * 3);
      tr.forEach((_, i) => { const f = i / Math.max(1, tr.length - 1); colors.set([0.98 - 0.1 * f, 0.98 - 0.78 * f, 0.99 - 0.9 * f], 3 * i); });
      trail.geometry.setAttribute("color", new THREE.BufferAttribute(colors, 3));
      trail.visible = $("show-trail").checked;
      // The camera on the undeflected arm's bounds, in the scene's frame.
      frame.updateMatrixWorld();
      const box = new THREE.Box3().setFromPoints(pts.map((p) => new THREE.Vector3(...point(p, 0)).applyMatrix4(frame.matrixWorld)));
      const c = box.getCenter(new THREE.Vector3()), r = Math.max(0.5, box.getSize(new THREE.Vector3()).length());
      camera.position.set(c.x + 0.6 * r, c.y + 0.9 * r, c.z + 1.8 * r);
      camera.lookAt(c.x, c.y * 0.7, c.z);
      for (const b of [...joints, eecp]) b.scale.setScalar(r / 2.7);  // the balls' sizes as on the paper's arm
    }
    renderer.render(scene, camera);
  };
}

// Without WebGL (a lab PC without a GPU driver): the arm from the side, on a 2-D canvas.
function init2d() {
  const ctx = canvas.getContext("2d");
  $("renderer").textContent = "2-D canvas (no WebGL here)";
  return () => {
    const w = (canvas.width = canvas.clientWidth), h = (canvas.height = canvas.clientHeight);
    ctx.fillStyle = "#fbfbfd"; ctx.fillRect(0, 0, w, h);
    const a = state.arm;
    if (!a) return;
    // From the side: the distance from the vertical axis across, the height up.
    const side = a.up === "z" ? (p) => [Math.hypot(p[0], p[1]), p[2]] : (p) => [Math.hypot(p[0], p[2]), p[1]];
    const all = armPoints(a).map((p) => side(point(p, 0)));
    const reach = Math.max(0.5, ...all.map((p) => Math.hypot(p[0], p[1])));
    const s = Math.min(w, h) / (1.25 * reach), ox = w * 0.15, oy = h * 0.85;
    const xy = (p) => { const q = side(p); return [ox + s * q[0], oy - s * q[1]]; };
    const path = (pts, color, width) => {
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.beginPath();
      pts.forEach((p, i) => (i ? ctx.lineTo(...xy(p)) : ctx.moveTo(...xy(p)))); ctx.stroke();
    };
    const k = scaleOf(), pts = armPoints(a);
    if ($("show-ghost").checked) path(pts.map((p) => point(p, 0)), "#999", 2);
    if ($("show-trail").checked) path(state.trail.map((p) => point(p, k)), "#f90", 1);
    path(pts.map((p) => point(p, k)), "#2266dd", 4);
    const e = xy(point(pts[pts.length - 1], k));
    ctx.fillStyle = "#dd3311"; ctx.beginPath(); ctx.arc(e[0], e[1], 6, 0, 7); ctx.fill();
  };
}

function frame() {
  if (draw) draw();
  $("msg-count").textContent = state.messages;
  for (const k of Object.keys(charts)) if (state.series[k].length) charts[k].setData(state.series[k]);
  requestAnimationFrame(frame);
}

(async () => {
  try {
    const probe = document.createElement("canvas");
    if (!probe.getContext("webgl2") && !probe.getContext("webgl")) throw new Error("no WebGL");
    draw = await initThree();
  } catch (e) {
    draw = init2d();
  }
  connect();
  requestAnimationFrame(frame);
})();
