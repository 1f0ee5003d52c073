// slim-fg live belief page: plain JavaScript and one canvas, no build step.
// Reads the session id from the URL (/sessions/ID/view) and the token from ?token=, draws the
// map once, then redraws the belief after every server-sent "state" event.
"use strict";

const COLORS = {
  target: "#d62728", landmark: "#1f77b4", gmm: "#ff7f0e", view: "#2ca02c",
  path: "#222222", truth: "#9467bd", wall: "#546e7a", furniture: "#8d6e63",
};
const ROOM_FILLS = ["#e3f2fd", "#fff3e0", "#e8f5e9", "#fce4ec", "#ede7f6", "#f1f8e9", "#fffde7"];
const MAX_PARTICLES = 2000;
const MARGIN = 24;

const sessionId = decodeURIComponent(location.pathname.split("/")[2] || "");
const token = new URLSearchParams(location.search).get("token");
const canvas = document.getElementById("map");
const ctx = canvas.getContext("2d");
const statusEl = document.getElementById("status");
let map = null;
let frame = null;
let fetching = false;
let pending = false;

function api(path) {
  const headers = token ? { Authorization: "Bearer " + token } : {};
  return fetch(path, { headers, cache: "no-store" }).then((r) => {
    if (!r.ok) { return r.json().then((e) => { throw new Error(r.status + " " + e.detail); }); }
    return r.json();
  });
}

function setStatus(text, cls) {
  statusEl.textContent = text;
  statusEl.className = cls || "";
}

function makeFrame(m) {
  const dx = m.bounds_max[0] - m.bounds_min[0];
  const dy = m.bounds_max[1] - m.bounds_min[1];
  const width = canvas.width;
  canvas.height = Math.max(400, Math.min(760, Math.round(width * dy / dx)));
  const s = Math.min((width - 2 * MARGIN) / dx, (canvas.height - 2 * MARGIN) / dy);
  return {
    s,
    x: (x) => MARGIN + (x - m.bounds_min[0]) * s,
    y: (y) => canvas.height - MARGIN - (y - m.bounds_min[1]) * s,
  };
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

function label(text, x, y, color, font) {
  ctx.font = font || "12px DejaVu Sans, sans-serif";
  ctx.fillStyle = color || "#333";
  ctx.textAlign = "center";
  ctx.fillText(text, frame.x(x), frame.y(y));
}

function centroid(points) {
  let sx = 0, sy = 0;
  points.forEach((p) => { sx += p[0]; sy += p[1]; });
  return [sx / points.length, sy / points.length];
}

function drawMap() {
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  map.rooms.forEach((room, i) => polygon(room.polygon, ROOM_FILLS[i % ROOM_FILLS.length], "#b0bec5", 1));
  map.obstacles.forEach((o) => polygon(o.footprint, COLORS.wall, null));
  map.landmarks.forEach((o) => polygon(o.footprint, "#efebe9", COLORS.furniture, 1.5));
  map.rooms.forEach((room) => {
    const c = centroid(room.polygon);
    label(room.class_name, c[0], c[1], "#78909c", "bold 14px DejaVu Sans, sans-serif");
  });
  map.landmarks.forEach((o) => {
    const c = centroid(o.footprint);
    label(o.class_name, c[0], c[1] - 0.05, "#5d4037", "11px DejaVu Sans, sans-serif");
  });
}

function drawParticles(obj, color, base, gain, max) {
  ctx.fillStyle = color;
  const n = obj.weights.length;
  obj.positions.forEach((p, i) => {
    const r = Math.min(max, base + gain * Math.sqrt(obj.weights[i] * n));
    ctx.beginPath();
    ctx.arc(frame.x(p[0]), frame.y(p[1]), r, 0, 2 * Math.PI);
    ctx.fill();
  });
  return n;
}

function drawEllipse(mean, cov, color) {
  // 2-sigma ellipse of the xy marginal: eigen-decomposition of the 2x2 covariance.
  const a = cov[0][0], b = cov[0][1], c = cov[1][1];
  const root = Math.sqrt(((a - c) / 2) ** 2 + b * b);
  const l1 = (a + c) / 2 + root, l2 = Math.max((a + c) / 2 - root, 1e-9);
  const angle = 0.5 * Math.atan2(2 * b, a - c);
  ctx.beginPath();
  ctx.ellipse(frame.x(mean[0]), frame.y(mean[1]), 2 * Math.sqrt(l1) * frame.s,
              2 * Math.sqrt(l2) * frame.s, -angle, 0, 2 * Math.PI);
  ctx.strokeStyle = color;
  ctx.lineWidth = 2;
  ctx.stroke();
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

function drawView(view) {
  const x = frame.x(view.pose.x), y = frame.y(view.pose.y), yaw = -view.pose.yaw;
  const half = (map.hfov_rad || 1.047) / 2, reach = 2.0 * frame.s;
  ctx.beginPath();
  ctx.moveTo(x, y);
  ctx.arc(x, y, reach, yaw - half, yaw + half);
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

function drawBelief(b) {
  drawMap();
  let nLandmark = 0, nTarget = 0;
  b.objects.filter((o) => o.role === "landmark").forEach((o) => { nLandmark += drawParticles(o, COLORS.landmark, 1.2, 0, 1.2); });
  b.gmms.forEach((g) => g.means.forEach((m, k) => drawEllipse(m, g.covariances[k], COLORS.gmm)));
  b.objects.filter((o) => o.role === "target").forEach((o) => { nTarget += drawParticles(o, COLORS.target, 2, 1.5, 7); });
  if (b.trajectory.length > 1) {
    ctx.beginPath();
    b.trajectory.forEach((p, i) => (i ? ctx.lineTo(frame.x(p[0]), frame.y(p[1])) : ctx.moveTo(frame.x(p[0]), frame.y(p[1]))));
    ctx.strokeStyle = COLORS.path;
    ctx.lineWidth = 2.5;
    ctx.stroke();
  }
  b.history.forEach((v) => drawPose(v.robot_pose, COLORS.path, 10));
  if (map.simulated_target) {
    const t = map.simulated_target.position;
    ctx.beginPath();
    ctx.rect(frame.x(t[0]) - 6, frame.y(t[1]) - 6, 12, 12);
    ctx.strokeStyle = COLORS.truth;
    ctx.lineWidth = 3;
    ctx.stroke();
  }
  if (b.planned && !b.found) drawView(b.planned);
  const hit = b.history.length ? b.history[b.history.length - 1] : null;
  if (b.found && hit) {
    hit.detections.filter((d) => d.class_name === b.target).forEach((d) => {
      ctx.beginPath();
      ctx.arc(frame.x(d.position[0]), frame.y(d.position[1]), 16, 0, 2 * Math.PI);
      ctx.strokeStyle = COLORS.view;
      ctx.lineWidth = 4;
      ctx.stroke();
    });
  }
  const d = canvas.dataset;
  d.version = String(b.version);
  d.observations = String(b.observations);
  d.targetParticles = String(nTarget);
  d.landmarkParticles = String(nLandmark);
  d.gmms = String(b.gmms.reduce((n, g) => n + g.means.length, 0));
  d.viewPose = b.planned ? [b.planned.pose.x, b.planned.pose.y, b.planned.pose.yaw].map((v) => v.toFixed(3)).join(",") : "";
  d.found = String(b.found);
  showFacts(b);
}

function showFacts(b) {
  const facts = [
    ["target", b.target], ["observations", b.observations], ["view poses", b.views],
    ["found", b.found ? "yes" : "no"],
  ];
  if (b.planned) {
    const p = b.planned;
    facts.push(["planned view", `(${p.pose.x.toFixed(2)}, ${p.pose.y.toFixed(2)}) yaw ${p.pose.yaw.toFixed(2)} tilt ${p.pose.tilt.toFixed(2)}`]);
    facts.push(["from", p.source]);
    facts.push(["utility", p.utility === null ? "–" : p.utility.toFixed(3)]);
    facts.push(["visible mass", p.visible_mass === null ? "–" : p.visible_mass.toFixed(3)]);
    facts.push(["path to it", p.path_length_m.toFixed(2) + " m"]);
  }
  const target = b.objects.find((o) => o.role === "target");
  if (target) facts.push(["target spread", target.spread_m.toFixed(2) + " m"]);
  document.getElementById("facts").innerHTML = facts.map(([k, v]) => `<dt>${k}</dt><dd>${v}</dd>`).join("");
  const rows = b.relations.map((r) => {
    const best = Object.entries(r.probabilities).sort((x, y) => y[1] - x[1])[0];
    return `<tr><td>${r.object}</td><td>${best[0]} ${best[1].toFixed(2)}</td><td class="num">${r.cooccurrence.toFixed(2)}</td></tr>`;
  });
  document.querySelector("#relations tbody").innerHTML = rows.join("");
  setStatus(b.found ? `FOUND the ${b.target} after ${b.views} view pose(s)` :
            `searching for the ${b.target}: ${b.observations} observation(s)`, b.found ? "found" : "");
}

function refresh() {
  if (fetching) { pending = true; return; }
  fetching = true;
  api(`/sessions/${encodeURIComponent(sessionId)}/belief?max_particles=${MAX_PARTICLES}`)
    .then(drawBelief)
    .catch((e) => setStatus("error: " + e.message, "closed"))
    .finally(() => {
      fetching = false;
      if (pending) { pending = false; refresh(); }
    });
}

function connect() {
  const query = token ? "?token=" + encodeURIComponent(token) : "";
  const events = new EventSource(`/sessions/${encodeURIComponent(sessionId)}/events${query}`);
  events.addEventListener("state", refresh);
  events.addEventListener("closed", () => { events.close(); setStatus("session closed", "closed"); });
  events.onerror = () => { if (events.readyState !== EventSource.CLOSED) setStatus("reconnecting…"); };
}

api(`/sessions/${encodeURIComponent(sessionId)}/map`)
  .then((m) => {
    map = m;
    frame = makeFrame(m);
    document.getElementById("title").textContent = "· " + m.name;
    drawMap();
    connect();
  })
  .catch((e) => setStatus("error: " + e.message, "closed"));
