// slim-fg live belief page: plain JavaScript and one canvas, no build step.
// The server embeds the session's map and belief in the page (#initial-state), so it draws on
// load, before and without the event stream. Then it reads /sessions/ID/events (server-sent
// events) with fetch() and refetches /belief after every "state" event. A streamed fetch, not
// EventSource: it can send the token as a header, and it does not hold headless Chrome's
// virtual time (--virtual-time-budget), which an open EventSource stops for good.
"use strict";

const COLORS = {
  target: "#d62728", landmark: "#1f77b4", gmm: "#ff7f0e", view: "#2ca02c",
  path: "#222222", truth: "#9467bd", wall: "#546e7a", furniture: "#8d6e63",
};
const ROOM_FILLS = ["#e3f2fd", "#fff3e0", "#e8f5e9", "#fce4ec", "#ede7f6", "#f1f8e9", "#fffde7"];
const MARGIN = 14;      // px around the map's bounds
const RETRY_MS = 2000;  // wait before reconnecting the event stream
const FONT = "DejaVu Sans, Helvetica, Arial, sans-serif";

const sessionId = decodeURIComponent(location.pathname.split("/")[2] || "");
const token = new URLSearchParams(location.search).get("token");
const tokenQuery = token ? "?token=" + encodeURIComponent(token) : "";
const base = `/sessions/${encodeURIComponent(sessionId)}`;
const canvas = document.getElementById("map");
const ctx = canvas.getContext("2d");
const statusEl = document.getElementById("status");
const liveEl = document.getElementById("live");
const embedded = document.getElementById("initial-state");
const initial = embedded ? JSON.parse(embedded.textContent) : null;
const maxParticles = (initial && initial.max_particles) || 2000;
let map = null;
let frame = null;
let belief = null;
let closed = false;
let fetching = false;
let pending = false;

document.getElementById("home").href = "/" + tokenQuery;

function headers() {
  return token ? { Authorization: "Bearer " + token } : {};
}

function api(path) {
  return fetch(path, { headers: headers(), cache: "no-store" }).then((r) => {
    if (!r.ok) { return r.json().then((e) => { throw new Error(r.status + " " + e.detail); }); }
    return r.json();
  });
}

function setStatus(text, cls) {
  statusEl.textContent = text;
  statusEl.className = cls || "";
}

function setLive(on, text) {
  liveEl.dataset.state = on ? "on" : "off";
  liveEl.textContent = text;
}

function el(tag, text, cls) {
  const e = document.createElement(tag);
  e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

// --- geometry: the map's bounds scaled to fit the space the window leaves -----------------
function layout() {
  const stage = document.getElementById("stage");
  const lo = map.bounds_min, hi = map.bounds_max;
  const dx = Math.max(hi[0] - lo[0], 1e-3), dy = Math.max(hi[1] - lo[1], 1e-3);
  const top = stage.getBoundingClientRect().top;
  const width = Math.max(160, stage.clientWidth - 2);                // canvas border
  const height = Math.max(160, window.innerHeight - top - 14);      // main's padding + border
  const s = Math.min((width - 2 * MARGIN) / dx, (height - 2 * MARGIN) / dy);
  const w = Math.round(dx * s + 2 * MARGIN), h = Math.round(dy * s + 2 * MARGIN);
  const dpr = window.devicePixelRatio || 1;
  canvas.style.width = w + "px";
  canvas.style.height = h + "px";
  canvas.width = Math.round(w * dpr);
  canvas.height = Math.round(h * dpr);
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  frame = {
    s, w, h, dx, dy,
    x: (x) => MARGIN + (x - lo[0]) * s,
    y: (y) => h - MARGIN - (y - lo[1]) * s,
  };
}

function clipToMap() {
  // Nothing the belief draws leaves the map: particles, ellipses, poses stay in its bounds.
  ctx.beginPath();
  ctx.rect(MARGIN, MARGIN, frame.dx * frame.s, frame.dy * frame.s);
  ctx.clip();
}

function polygon(points, fill, stroke, lineWidth) {
  ctx.beginPath();
  points.forEach((p, i) => {
    const px = frame.x(p[0]), py = frame.y(p[1]);
    if (i === 0) ctx.moveTo(px, py); else ctx.lineTo(px, py);
  });
  ctx.closePath();
  if (fill) { ctx.fillStyle = fill; ctx.fill(); }
  if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = lineWidth || 1; ctx.stroke(); }
}

function label(text, x, y, color, font, size, placed) {
  // Text with a white halo, so it reads over particles, ellipses and walls alike; moved up or
  // down a line when it would cover a label already drawn (``placed``: their boxes).
  ctx.font = font;
  const half = ctx.measureText(text).width / 2 + 2;
  const px = Math.min(Math.max(frame.x(x), half + 1), ctx.canvas.width - half - 1);  // whole on the canvas
  const box = (py) => [px - half, py - size / 2 - 1, px + half, py + size / 2 + 1];
  const free = (b) => placed.every((q) => b[2] < q[0] || b[0] > q[2] || b[3] < q[1] || b[1] > q[3]);
  const offsets = [0, -(size + 4), size + 4];
  const py = frame.y(y) + (offsets.find((o) => free(box(frame.y(y) + o))) || 0);
  placed.push(box(py));
  ctx.textAlign = "center";
  ctx.textBaseline = "middle";
  ctx.lineJoin = "round";
  ctx.lineWidth = 4;
  ctx.strokeStyle = "rgba(255, 255, 255, 0.92)";
  ctx.strokeText(text, px, py);
  ctx.fillStyle = color;
  ctx.fillText(text, px, py);
}

function nameOf(id, className) {
  // The one naming of the map and the table (and of slim-fg's pictures): the class, and the id
  // in brackets where it is not just the class ("sofa", "tv stand (tv_bench)").
  return id === className || id === className.replace(/ /g, "_") ? className : `${className} (${id})`;
}

function centroid(points) {
  let sx = 0, sy = 0;
  points.forEach((p) => { sx += p[0]; sy += p[1]; });
  return [sx / points.length, sy / points.length];
}

// --- drawing --------------------------------------------------------------------------------
function drawMap() {
  map.rooms.forEach((room, i) => polygon(room.polygon, ROOM_FILLS[i % ROOM_FILLS.length], "#b0bec5", 1));
  map.obstacles.forEach((o) => polygon(o.footprint, COLORS.wall, null));
  map.landmarks.forEach((o) => polygon(o.footprint, "#efebe9", COLORS.furniture, 1.5));
}

function drawLabels() {
  const placed = [];
  map.rooms.forEach((room) => {
    const c = centroid(room.polygon);
    label(nameOf(room.id, room.class_name), c[0], c[1], "#607d8b", `bold 14px ${FONT}`, 14, placed);
  });
  map.landmarks.forEach((o) => {
    const c = centroid(o.footprint);
    label(nameOf(o.id, o.class_name), c[0], c[1], "#4e342e", `11px ${FONT}`, 11, placed);
  });
}

function drawParticles(obj, color, base, gain, max) {
  // Dots; the target's particles on the floor (z <= floor_z: the resting lattice's floor
  // points) as rings, so that they read apart from those on furniture tops.
  ctx.fillStyle = color;
  ctx.strokeStyle = color;
  ctx.lineWidth = 1.5;
  const n = obj.weights.length;
  const floor = obj.floor_z === null || obj.floor_z === undefined ? -Infinity : obj.floor_z;
  obj.positions.forEach((p, i) => {
    const r = Math.min(max, base + gain * Math.sqrt(obj.weights[i] * n));
    ctx.beginPath();
    ctx.arc(frame.x(p[0]), frame.y(p[1]), r, 0, 2 * Math.PI);
    if (p[2] <= floor) ctx.stroke(); else ctx.fill();
  });
  return n;
}

function drawEllipse(mean, cov, weight, color) {
  // 2-sigma ellipse of the xy marginal: eigen-decomposition of the 2x2 covariance. A semi-axis
  // longer than half the map's larger side (the ellipse is wider than the map) is capped there
  // and the ellipse drawn dashed. Light components are drawn fainter and thinner.
  const a = cov[0][0], b = cov[0][1], c = cov[1][1];
  if (![a, b, c, mean[0], mean[1]].every(Number.isFinite)) return;
  const root = Math.sqrt(((a - c) / 2) ** 2 + b * b);
  const l1 = Math.max((a + c) / 2 + root, 1e-12), l2 = Math.max((a + c) / 2 - root, 1e-12);
  const angle = 0.5 * Math.atan2(2 * b, a - c);
  const cap = 0.5 * Math.max(frame.dx, frame.dy);
  const r1 = 2 * Math.sqrt(l1), r2 = 2 * Math.sqrt(l2);
  ctx.beginPath();
  ctx.ellipse(frame.x(mean[0]), frame.y(mean[1]), Math.min(r1, cap) * frame.s,
              Math.min(r2, cap) * frame.s, -angle, 0, 2 * Math.PI);
  const w = Math.min(Math.max(weight, 0), 1);
  ctx.setLineDash(r1 > cap ? [8, 6] : []);
  ctx.strokeStyle = color;
  ctx.globalAlpha = 0.45 + 0.55 * Math.sqrt(w);
  ctx.lineWidth = 1.25 + 2.5 * w;
  ctx.stroke();
  ctx.globalAlpha = 1;
  ctx.setLineDash([]);
}

function drawPose(pose, color, size) {
  const x = frame.x(pose.x), y = frame.y(pose.y), yaw = -pose.yaw;
  ctx.beginPath();
  ctx.moveTo(x + size * Math.cos(yaw), y + size * Math.sin(yaw));
  ctx.lineTo(x + size * 0.6 * Math.cos(yaw + 2.4), y + size * 0.6 * Math.sin(yaw + 2.4));
  ctx.lineTo(x + size * 0.6 * Math.cos(yaw - 2.4), y + size * 0.6 * Math.sin(yaw - 2.4));
  ctx.closePath();
  ctx.fillStyle = color;
  ctx.fill();
}

function reachAlong(ox, oy, dx, dy, far) {
  // Distance [m] from (ox, oy) along the unit direction (dx, dy) to the first wall edge, at most
  // ``far``: the view cone stops at walls, as in slim-fg's pictures (belief_gif.view_fan).
  let best = far;
  map.obstacles.forEach((o) => {
    if (o.kind !== "wall" && o.kind !== "door_frame") return;
    const f = o.footprint;
    for (let i = 0; i < f.length; i++) {
      const a = f[i], b = f[(i + 1) % f.length];
      const ex = b[0] - a[0], ey = b[1] - a[1];
      const den = dx * ey - dy * ex;
      if (Math.abs(den) < 1e-12) continue;
      const ax = a[0] - ox, ay = a[1] - oy;
      const t = (ax * ey - ay * ex) / den, u = (ax * dy - ay * dx) / den;
      if (t > 1e-9 && u >= 0 && u <= 1 && t < best) best = t;
    }
  });
  return best;
}

function drawView(view) {
  const x = frame.x(view.pose.x), y = frame.y(view.pose.y);
  const half = (map.hfov_rad || 1.047) / 2, far = 2.0, rays = 49;
  ctx.beginPath();
  ctx.moveTo(x, y);
  for (let i = 0; i < rays; i++) {
    const a = view.pose.yaw - half + (2 * half * i) / (rays - 1);
    const r = reachAlong(view.pose.x, view.pose.y, Math.cos(a), Math.sin(a), far);
    ctx.lineTo(frame.x(view.pose.x + r * Math.cos(a)), frame.y(view.pose.y + r * Math.sin(a)));
  }
  ctx.closePath();
  ctx.fillStyle = "rgba(44, 160, 44, 0.18)";
  ctx.fill();
  if (view.path && view.path.length > 1) {
    ctx.beginPath();
    view.path.forEach((p, i) => (i ? ctx.lineTo(frame.x(p[0]), frame.y(p[1])) : ctx.moveTo(frame.x(p[0]), frame.y(p[1]))));
    ctx.setLineDash([6, 4]);
    ctx.strokeStyle = COLORS.view;
    ctx.lineWidth = 2;
    ctx.stroke();
    ctx.setLineDash([]);
  }
  ctx.beginPath();
  ctx.arc(x, y, 7, 0, 2 * Math.PI);
  ctx.fillStyle = COLORS.view;
  ctx.fill();
  drawPose(view.pose, COLORS.view, 16);
}

function draw() {
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, frame.w, frame.h);
  drawMap();
  const b = belief;
  let nLandmark = 0, nTarget = 0;
  ctx.save();
  clipToMap();
  if (b) {
    b.objects.filter((o) => o.role === "landmark").forEach((o) => { nLandmark += drawParticles(o, COLORS.landmark, 1.2, 0, 1.2); });
    b.gmms.forEach((g) => g.means.forEach((m, k) => drawEllipse(m, g.covariances[k], g.weights[k], COLORS.gmm)));
    b.objects.filter((o) => o.role === "target").forEach((o) => { nTarget += drawParticles(o, COLORS.target, 2, 1.5, 7); });
  }
  ctx.restore();
  drawLabels();  // above the particles, below the robot's path and poses
  ctx.save();
  clipToMap();
  if (b && b.trajectory.length > 1) {
    ctx.beginPath();
    b.trajectory.forEach((p, i) => (i ? ctx.lineTo(frame.x(p[0]), frame.y(p[1])) : ctx.moveTo(frame.x(p[0]), frame.y(p[1]))));
    ctx.strokeStyle = COLORS.path;
    ctx.lineWidth = 2.5;
    ctx.stroke();
  }
  if (b) b.history.forEach((v) => drawPose(v.robot_pose, COLORS.path, 10));
  if (map.simulated_target) {
    const t = map.simulated_target.position;
    ctx.beginPath();
    ctx.rect(frame.x(t[0]) - 6, frame.y(t[1]) - 6, 12, 12);
    ctx.strokeStyle = COLORS.truth;
    ctx.lineWidth = 3;
    ctx.stroke();
  }
  if (b && b.planned) drawView(b.planned);  // after FOUND too: the pose it was found from
  const hit = b && b.history.length ? b.history[b.history.length - 1] : null;
  if (b && b.found && hit) {
    hit.detections.filter((d) => d.class_name === b.target).forEach((d) => {
      ctx.beginPath();
      ctx.arc(frame.x(d.position[0]), frame.y(d.position[1]), 16, 0, 2 * Math.PI);
      ctx.strokeStyle = COLORS.view;
      ctx.lineWidth = 4;
      ctx.stroke();
    });
  }
  ctx.restore();
  if (!b) return;
  const d = canvas.dataset;
  d.version = String(b.version);
  d.observations = String(b.observations);
  d.targetParticles = String(nTarget);
  d.landmarkParticles = String(nLandmark);
  d.gmms = String(b.gmms.reduce((n, g) => n + g.means.length, 0));
  d.viewPose = b.planned ? [b.planned.pose.x, b.planned.pose.y, b.planned.pose.yaw].map((v) => v.toFixed(3)).join(",") : "";
  d.found = String(b.found);
  d.mapBox = [MARGIN, MARGIN, frame.dx * frame.s, frame.dy * frame.s].map((v) => v.toFixed(1)).join(",");
  showFacts(b);
}

function showFacts(b) {
  const facts = [
    ["target", b.target], ["observations", b.observations], ["view poses", b.views],
    ["found", b.found ? "yes" : "no"],
  ];
  if (b.planned) {
    const p = b.planned;
    facts.push([b.found ? "last view" : "next view",
                `(${p.pose.x.toFixed(2)}, ${p.pose.y.toFixed(2)}) yaw ${p.pose.yaw.toFixed(2)} tilt ${p.pose.tilt.toFixed(2)}`]);
    facts.push(["from", p.source]);
    facts.push(["utility", p.utility === null ? "–" : p.utility.toFixed(3)]);
    facts.push(["visible mass", p.visible_mass === null ? "–" : p.visible_mass.toFixed(3)]);
    facts.push(["path to it", p.path_length_m.toFixed(2) + " m"]);
  }
  const target = b.objects.find((o) => o.role === "target");
  if (target) facts.push(["target spread", target.spread_m.toFixed(2) + " m"]);
  document.getElementById("facts").replaceChildren(
    ...facts.flatMap(([k, v]) => [el("dt", k), el("dd", String(v))]));
  const rows = b.relations.map((r) => {
    const best = Object.entries(r.probabilities).sort((x, y) => y[1] - x[1])[0];
    const tr = document.createElement("tr");
    tr.append(el("td", nameOf(r.object, r.class_name)), el("td", `${best[0]} ${best[1].toFixed(2)}`),
              el("td", r.cooccurrence.toFixed(2), "num"));
    return tr;
  });
  document.querySelector("#relations tbody").replaceChildren(...rows);
  const text = b.found ? `FOUND the ${b.target} after ${b.views} view pose(s)` :
    `searching for the ${b.target}: ${b.observations} observation(s)`;
  setStatus(closed ? text + " · session closed" : text, closed ? "closed" : (b.found ? "found" : ""));
}

// --- updates ------------------------------------------------------------------------------
function refresh() {
  if (fetching) { pending = true; return; }
  fetching = true;
  api(`${base}/belief?max_particles=${maxParticles}`)
    .then((b) => { belief = b; draw(); })
    .catch((e) => { if (!closed) setStatus("error: " + e.message, "closed"); })
    .finally(() => {
      fetching = false;
      if (pending) { pending = false; refresh(); }
    });
}

function sessionClosed() {
  closed = true;
  setLive(false, "not live");
  const text = belief ? statusEl.textContent.replace(/ · session closed$/, "") + " · " : "";
  setStatus(text + "session closed", "closed");
}

function onEvent(block) {
  let event = "message", data = "";
  block.split("\n").forEach((line) => {
    if (line.startsWith("event:")) event = line.slice(6).trim();
    else if (line.startsWith("data:")) data += line.slice(5).trim();
  });
  if (event === "state") {
    const version = JSON.parse(data || "{}").version;
    if (!belief || !(version <= belief.version)) refresh();
  } else if (event === "closed") {
    sessionClosed();
  }
}

async function listen() {
  while (!closed) {
    try {
      const r = await fetch(`${base}/events`, { headers: headers(), cache: "no-store" });
      if (r.status === 404) { sessionClosed(); return; }
      if (r.status === 401) { setStatus("error: 401 missing or wrong token (add ?token=TOKEN)", "closed"); setLive(false, "not live"); return; }
      if (!r.ok || !r.body) throw new Error(String(r.status));
      setLive(true, "live");
      const reader = r.body.getReader();
      const decoder = new TextDecoder();
      let buffer = "";
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += decoder.decode(value, { stream: true }).replace(/\r\n/g, "\n");
        let end;
        while ((end = buffer.indexOf("\n\n")) >= 0) {
          onEvent(buffer.slice(0, end));
          buffer = buffer.slice(end + 2);
        }
        if (closed) { reader.cancel(); return; }
      }
    } catch (e) {
      // the server went away or the network dropped: try again below
    }
    if (closed) return;
    setLive(false, "reconnecting…");
    await new Promise((resolve) => setTimeout(resolve, RETRY_MS));
  }
}

function start(m, b) {
  map = m;
  belief = b;
  document.getElementById("title").textContent = "· " + m.name;
  if (b) document.title = `slim-fg: ${b.target} in ${m.name}`;
  layout();
  draw();
  let queued = false;
  window.addEventListener("resize", () => {
    if (queued) return;
    queued = true;
    requestAnimationFrame(() => { queued = false; layout(); draw(); });
  });
  listen();
}

if (initial) {
  start(initial.map, initial.belief);  // drawn now, before the page's load event
} else {  // the page without its state (opened from a file): fetch it first
  Promise.all([api(`${base}/map`), api(`${base}/belief?max_particles=${maxParticles}`)])
    .then(([m, b]) => start(m, b))
    .catch((e) => setStatus("error: " + e.message, "closed"));
}
