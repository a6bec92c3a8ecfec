// The BRIDS dashboard: polls brids_web's GET /api/state and draws it (no library, works
// offline). Operator buttons (only when the node runs with web.control) POST /api/control.
"use strict";

const SVG = "http://www.w3.org/2000/svg";
const POLL_MS = 250;

function el(tag, attrs, parent) {
  const e = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

function robotColour(id) {
  const hue = ((id * 0.381966) % 1) * 360;
  return `hsl(${hue.toFixed(0)}, 75%, 55%)`;
}

function fmt(v, digits) {
  return v === null || v === undefined ? "–" : Number(v).toFixed(digits);
}

function drawArena(s) {
  const svg = document.getElementById("arena");
  const w = s.arena.width_mm, h = s.arena.height_mm, m = 30;
  svg.setAttribute("viewBox", `${-m} ${-m} ${w + 2 * m} ${h + 2 * m}`);
  svg.replaceChildren();
  // World y is up; the picture's y is down.
  const g = el("g", { transform: `translate(0 ${h}) scale(1 -1)` }, svg);
  el("rect", { x: 0, y: 0, width: w, height: h, fill: "#262a30", stroke: "#aaa", "stroke-width": 6 }, g);
  el("circle", { cx: s.goal.x_mm, cy: s.goal.y_mm, r: Math.max(s.goal.arrival_radius_mm, 8),
                 fill: "none", stroke: "#3c3", "stroke-width": 5, id: "goal" }, g);
  el("circle", { cx: s.goal.x_mm, cy: s.goal.y_mm, r: 6, fill: "#3c3" }, g);
  if (s.trail.length > 1) {
    el("polyline", { points: s.trail.map((p) => `${p[0]},${p[1]}`).join(" "), fill: "none",
                     stroke: "#e6b84d", "stroke-width": 4, "stroke-opacity": 0.7, id: "trail" }, g);
  }
  const rr = Math.max(s.robot_radius_mm, 10);
  for (const r of s.robots) {
    const rg = el("g", { class: "robot", "data-id": r.id, "data-x": r.x_mm.toFixed(1),
                         "data-y": r.y_mm.toFixed(1),
                         transform: `translate(${r.x_mm} ${r.y_mm}) rotate(${(r.theta_rad * 180) / Math.PI})` }, g);
    el("circle", { r: rr, fill: robotColour(r.id), stroke: "#111", "stroke-width": 3 }, rg);
    el("line", { x1: 0, y1: 0, x2: rr * 1.6, y2: 0, stroke: "#fff", "stroke-width": 7 }, rg);
    const t = el("text", { x: r.x_mm + rr + 6, y: -(r.y_mm + rr + 6), fill: "#fff", "font-size": 60,
                           transform: "scale(1 -1)" }, g);
    t.textContent = String(r.id);
  }
  if (s.beetle) {
    const b = s.beetle, br = Math.max(s.beetle_radius_mm, 8);
    const bg = el("g", { id: "beetle", "data-x": b.x_mm.toFixed(1), "data-y": b.y_mm.toFixed(1),
                         transform: `translate(${b.x_mm} ${b.y_mm}) rotate(${(b.theta_rad * 180) / Math.PI})` }, g);
    el("ellipse", { rx: br * 1.3, ry: br * 0.8, fill: "#8b5a24", stroke: "#f0c060", "stroke-width": 3 }, bg);
    el("line", { x1: 0, y1: 0, x2: br * 2, y2: 0, stroke: "#f0c060", "stroke-width": 5 }, bg);
  }
}

function drawAgents(s) {
  const body = document.querySelector("#agents tbody");
  body.replaceChildren();
  for (const a of s.agents) {
    const tr = body.insertRow();
    tr.dataset.id = a.id;
    for (const v of [`agent ${a.id}`, fmt(a.reward, 3), fmt(a.score, 3), fmt(a.weight, 3)]) {
      tr.insertCell().textContent = v;
    }
  }
}

function drawEpisodes(s) {
  const body = document.querySelector("#episodes tbody");
  body.replaceChildren();
  for (const e of s.episodes) {
    const tr = body.insertRow();
    tr.dataset.episode = e.episode;
    const scores = e.scores.map((x) => `${x.id}: ${fmt(x.score, 2)}/${fmt(x.weight, 2)}`).join("  ");
    for (const v of [e.episode, e.arrived ? e.arrival_frame : `>${e.iterations}`,
                     fmt(e.mean_distance_mm, 1), scores]) {
      tr.insertCell().textContent = v;
    }
    tr.lastChild.className = "scores";
  }
}

function drawArrivalPlot(s) {
  const svg = document.getElementById("arrival-plot");
  svg.replaceChildren();
  const W = 400, H = 180, left = 40, bottom = 24, top = 10, right = 10;
  const n = Math.max(s.episodes.length, Math.min(s.episodes_planned, 10), 1);
  const ymax = Math.max(s.iterations, 1);
  const x = (ep) => left + ((ep - 0.5) / n) * (W - left - right);
  const y = (v) => H - bottom - (v / ymax) * (H - bottom - top);
  el("line", { x1: left, y1: H - bottom, x2: W - right, y2: H - bottom, stroke: "#889" }, svg);
  el("line", { x1: left, y1: top, x2: left, y2: H - bottom, stroke: "#889" }, svg);
  for (const v of [0, ymax / 2, ymax]) {
    const t = el("text", { x: left - 4, y: y(v) + 4, fill: "#aab", "font-size": 10, "text-anchor": "end" }, svg);
    t.textContent = String(Math.round(v));
  }
  const pts = [];
  for (const e of s.episodes) {
    const v = e.arrived ? e.arrival_frame : e.iterations;
    pts.push(`${x(e.episode)},${y(v)}`);
    el("circle", { cx: x(e.episode), cy: y(v), r: 4, fill: e.arrived ? "#4cf" : "none",
                   stroke: "#4cf", "stroke-width": 2, class: "arrival-point" }, svg);
    const t = el("text", { x: x(e.episode), y: H - bottom + 14, fill: "#aab", "font-size": 10, "text-anchor": "middle" }, svg);
    t.textContent = String(e.episode);
  }
  if (pts.length > 1) el("polyline", { points: pts.join(" "), fill: "none", stroke: "#4cf", "stroke-width": 1.5 }, svg);
}

function drawState(s) {
  document.getElementById("mode").textContent = s.mode;
  document.getElementById("episode").textContent = `${s.episode} / ${s.episodes_planned}`;
  document.getElementById("frame").textContent = `${s.frame} / ${s.iterations}`;
  document.getElementById("running").textContent = s.running ? "running" : "not running";
  const es = document.getElementById("estop-state");
  es.textContent = s.estop.latched ? "LATCHED" : "clear";
  es.className = s.estop.latched ? "latched" : "clear";
  es.title = s.estop.reason;
  document.getElementById("controls").hidden = !s.control;
  if (s.message) document.getElementById("message").textContent = s.message;
  document.getElementById("connection").textContent =
    `live · ${s.clients} Foxglove client(s) · ${s.dropped} message(s) dropped for slow clients`;
}

async function poll() {
  try {
    const r = await fetch("api/state", { cache: "no-store" });
    const s = await r.json();
    drawState(s);
    drawArena(s);
    drawAgents(s);
    drawEpisodes(s);
    drawArrivalPlot(s);
  } catch (err) {
    document.getElementById("connection").textContent = `no connection to brids_web (${err})`;
  }
  setTimeout(poll, POLL_MS);
}

for (const b of document.querySelectorAll("#controls button")) {
  b.addEventListener("click", async () => {
    try {
      const r = await fetch(`api/control?key=${b.dataset.key}`, { method: "POST" });
      const j = await r.json();
      document.getElementById("message").textContent = j.message || j.error;
    } catch (err) {
      document.getElementById("message").textContent = `not sent: ${err}`;
    }
  });
}

poll();
