// The class view (`swingspin view --mqtt URL`): one card per station, a
// small arm and the ISB angles; click a card to see that station large
// (the rig view's 3D scene, scene.js). Read-only: it sends nothing.
//
// The stream (/events) carries, as the server's header says
// (apps/mqtt/include/swingspin/mqtt/class_watch.hpp): samples (the
// station's own sample object plus "station"), {"view": "station"} state
// changes, {"view": "event"} events and, every second, {"view": "roster"}.
//
// The small arms are drawn on 2D canvases, in the same thorax frame as
// scene.js (ISB: X forward, Y up, Z right) seen from the front and right:
// a browser gives a page only a few WebGL contexts, a class needs 30 arms.
import { RigScene } from './scene.js';

const STATE_WORDS = { waiting: 'WAITING', live: 'LIVE', stale: 'STALE', offline: 'OFFLINE' };
const SILENT_AFTER_MS = 3000;  // no message (the heartbeat comes every second): lost
const MAX_EVENTS = 8;

const stations = new Map();  // name -> {card, canvas, state, sample, events, dirty}
let selected = null;
let scene = null;
let lastMessageAt = 0;

const grid = document.getElementById('grid');
const empty = document.getElementById('empty');
const detail = document.getElementById('detail');

// The camera: an orthographic view from the front and right, a little above.
const VIEW = normalize([1.0, 0.45, 0.8]);
const RIGHT = normalize(cross([0, 1, 0], VIEW));
const UP = cross(VIEW, RIGHT);

function normalize(v) { const n = Math.hypot(...v); return v.map((c) => c / n); }
function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// v rotated by the unit quaternion q = [w, x, y, z]: q v q^-1.
export function rotate(q, v) {
  const [w, x, y, z] = q;
  const u = [x, y, z];
  const t = cross(u, v).map((c) => 2 * c);
  const ut = cross(u, t);
  return [v[0] + w * t[0] + ut[0], v[1] + w * t[1] + ut[1], v[2] + w * t[2] + ut[2]];
}

// The elbow and the hand of a sample's arm (humerus one unit, forearm bent
// 90 deg forward, as scene.js draws them).
export function armPoints(q) {
  const elbow = rotate(q, [0, -1, 0]);
  const forearm = rotate(q, [0.6, 0, 0]);
  return { elbow, hand: [elbow[0] + forearm[0], elbow[1] + forearm[1], elbow[2] + forearm[2]] };
}

function card(name) {
  let s = stations.get(name);
  if (s) return s;
  const el = document.createElement('button');
  el.type = 'button';
  el.className = 'card';
  el.dataset.station = name;
  el.dataset.state = 'waiting';
  el.innerHTML = '<div class="card-head"><span class="card-name"></span><span class="badge"></span></div>' +
    '<canvas width="240" height="160" aria-hidden="true"></canvas>' +
    '<div class="angles"><span><small>plane</small><b data-a="plane">–</b></span>' +
    '<span><small>elevation</small><b data-a="elevation">–</b></span>' +
    '<span><small>axial</small><b data-a="axial">–</b></span></div><div class="card-foot"></div>';
  el.querySelector('.card-name').textContent = name;
  el.querySelector('.badge').textContent = STATE_WORDS.waiting;
  el.addEventListener('click', () => select(name));
  // Kept in name order.
  const after = [...grid.children].find((c) => c.dataset.station > name);
  grid.insertBefore(el, after ?? null);
  empty.hidden = true;
  s = { name, card: el, canvas: el.querySelector('canvas'), state: 'waiting', sample: null, events: [], dirty: true, source: '' };
  stations.set(name, s);
  return s;
}

function setState(s, state, info) {
  if (STATE_WORDS[state] === undefined) return;
  s.state = state;
  s.card.dataset.state = state;
  s.card.querySelector('.badge').textContent = STATE_WORDS[state];
  if (info) {
    const what = [info.command, info.source].filter((t) => typeof t === 'string' && t).join(': ');
    if (what) s.source = what;
    s.card.querySelector('.card-foot').textContent = s.source;
  }
  s.card.setAttribute('aria-label', `${s.name}: ${STATE_WORDS[state]}`);
  s.dirty = true;
  if (selected === s.name) showDetail();
}

function fmt(v) { return Number.isFinite(v) ? `${(v + 0).toFixed(0)}°` : '–'; }

function onSample(m) {
  if (typeof m.station !== 'string') return;
  const s = card(m.station);
  s.sample = m;
  s.dirty = true;
}

function onMessage(text) {
  lastMessageAt = performance.now();
  let m;
  try { m = JSON.parse(text); } catch { return; }
  if (!m || typeof m !== 'object') return;
  if (m.view === 'roster') {
    for (const st of Array.isArray(m.stations) ? m.stations : []) {
      if (typeof st.station !== 'string') continue;
      const s = card(st.station);
      setState(s, st.state, st);
      // A page that opened late has no sample yet: the roster's newest.
      const last = st.sample;
      if (last && typeof last === 'object' && Number.isFinite(last.t_s) &&
          !(s.sample && s.sample.t_s >= last.t_s)) {
        onSample(last);
      }
    }
  } else if (m.view === 'station') {
    if (typeof m.station === 'string') setState(card(m.station), m.state, m);
  } else if (m.view === 'event') {
    if (typeof m.station !== 'string') return;
    const s = card(m.station);
    s.events.unshift(m);
    s.events.length = Math.min(s.events.length, MAX_EVENTS);
    if (selected === s.name) showDetail();
  } else if (m.view === undefined) {
    onSample(m);
  }
}

function drawCard(s) {
  const c = s.canvas;
  const ctx = c.getContext('2d');
  const w = c.width;
  const h = c.height;
  ctx.clearRect(0, 0, w, h);
  const scale = h * 0.36;
  const px = (p) => [w * 0.58 + dot(p, RIGHT) * scale, h * 0.3 - dot(p, UP) * scale];
  const line = (a, b, color, width) => {
    const [ax, ay] = px(a);
    const [bx, by] = px(b);
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.lineCap = 'round';
    ctx.beginPath();
    ctx.moveTo(ax, ay);
    ctx.lineTo(bx, by);
    ctx.stroke();
  };
  // The thorax: the shoulders' line and the spine, the sternum forward.
  line([0, 0, 0], [0, 0, -1.1], '#64748b', 4);
  line([0, 0, -0.55], [0, -1.3, -0.55], '#64748b', 4);
  line([0, -0.2, -0.55], [0.35, -0.2, -0.55], '#f87171', 2);  // X: forward
  const q = s.sample?.q_thorax_humerus;
  if (Array.isArray(q) && q.length === 4 && q.every(Number.isFinite)) {
    const { elbow, hand } = armPoints(q);
    const live = s.state === 'live';
    line([0, 0, 0], elbow, live ? '#e2e8f0' : '#94a3b8', 7);
    line(elbow, hand, live ? '#facc15' : '#a3a3a3', 5);
  }
  const isb = s.sample?.isb ?? {};
  for (const [key, v] of [['plane', isb.plane_deg], ['elevation', isb.elevation_deg], ['axial', isb.axial_deg]]) {
    s.card.querySelector(`[data-a="${key}"]`).textContent = fmt(v);
  }
}

function showDetail() {
  const s = stations.get(selected);
  if (!s) return;
  document.getElementById('detail-name').textContent = s.name;
  const badge = document.getElementById('detail-state');
  badge.textContent = STATE_WORDS[s.state];
  document.getElementById('detail-source').textContent = s.source;
  const list = document.getElementById('detail-events');
  list.replaceChildren(...s.events.map((e) => {
    const li = document.createElement('li');
    li.textContent = `${e.utc ?? ''} ${e.event}${typeof e.message === 'string' ? `: ${e.message}` : ''}`;
    return li;
  }));
}

function select(name) {
  selected = name;
  detail.hidden = false;
  if (!scene) scene = new RigScene(document.getElementById('detail-scene'));
  scene.clearTrail();
  const s = stations.get(name);
  if (s?.sample) scene.setSample(s.sample);
  showDetail();
  document.getElementById('detail-close').focus();
}

function closeDetail() {
  const was = selected;
  selected = null;
  detail.hidden = true;
  stations.get(was)?.card.focus();
}
document.getElementById('detail-close').addEventListener('click', closeDetail);
document.addEventListener('keydown', (e) => { if (e.key === 'Escape' && selected) closeDetail(); });

function showConnection() {
  const silent = performance.now() - lastMessageAt > SILENT_AFTER_MS;
  const state = lastMessageAt === 0 ? 'connecting' : silent ? 'disconnected' : 'live';
  const box = document.getElementById('status');
  if (box.dataset.state === state) return;
  box.dataset.state = state;
  document.getElementById('status-word').textContent = state.toUpperCase();
  document.getElementById('status-detail').textContent =
    state === 'live' ? `${stations.size} stations` : state === 'connecting' ? 'to the class view…' : 'the class view is not answering; retrying';
}

let lastSelectedSample = null;
function frame() {
  for (const s of stations.values()) {
    if (s.dirty) {
      s.dirty = false;
      drawCard(s);
    }
  }
  if (selected && scene) {
    const s = stations.get(selected);
    if (s?.sample && s.sample !== lastSelectedSample) {
      lastSelectedSample = s.sample;
      scene.addToPath(s.sample);
      scene.setSample(s.sample);
      const isb = s.sample.isb ?? {};
      document.getElementById('detail-angles').textContent =
        `plane ${fmt(isb.plane_deg)}  elevation ${fmt(isb.elevation_deg)}  axial ${fmt(isb.axial_deg)}`;
    }
    scene.render();
  }
  showConnection();
  requestAnimationFrame(frame);
}

const source = new EventSource('/events');
source.onmessage = (e) => onMessage(e.data);
source.addEventListener('heartbeat', () => { lastMessageAt = performance.now(); });
requestAnimationFrame(frame);

// For tests and the curious.
window.swingspinClass = {
  stations: () => [...stations.values()].map((s) => ({ name: s.name, state: s.state, t_s: s.sample?.t_s ?? null })),
  select,
  selected: () => selected,
  sceneElbow: () => scene?.elbowPosition() ?? null,
};
