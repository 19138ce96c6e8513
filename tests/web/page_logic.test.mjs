// The page's logic without a browser (node --test): the stream's states
// (LIVE, STALE, DISCONNECTED) on a fake clock and a fake EventSource, the
// plotted history, the plots' angle axes, the number format, and how the
// page tells a mirror's report from a readout sample.
import assert from 'node:assert/strict';
import { test } from 'node:test';

import { DEFAULT_RANGE_DEG, angleRange, angleTicks } from '../../apps/web/page/axes.js';
import { formatDeg } from '../../apps/web/page/panel.js';
import { GAP_S, History, WINDOW_S } from '../../apps/web/page/history.js';
import {
  armSample, errorRange, errorTicks, isMirrorEvent, mirrorState,
} from '../../apps/web/page/mirror.js';
import {
  REOPEN_AFTER_MS, SILENT_AFTER_MS, STALE_AFTER_MS, SampleStream, readyStates,
} from '../../apps/web/page/stream.js';

class FakeSource {
  constructor(url) {
    this.url = url;
    this.readyState = readyStates.CONNECTING;
    this.listeners = {};
    this.closed = false;
  }
  addEventListener(name, fn) { this.listeners[name] = fn; }
  close() { this.closed = true; this.readyState = readyStates.CLOSED; }
  // What the browser does:
  opened() { this.readyState = readyStates.OPEN; this.onopen?.(); }
  message(data) { this.onmessage?.({ data }); }
  heartbeat() { this.listeners.heartbeat?.({ data: '{}' }); }
  lost() { this.readyState = readyStates.CONNECTING; this.onerror?.(); }
  gaveUp() { this.readyState = readyStates.CLOSED; this.onerror?.(); }
}

function rig() {
  const clock = { t: 0 };
  const sources = [];
  const seen = [];
  const stream = new SampleStream({
    now: () => clock.t,
    makeSource: (url) => { const s = new FakeSource(url); sources.push(s); return s; },
    onSample: (s) => seen.push(s),
  });
  return { clock, sources, seen, stream };
}

const sample = (t_s, extra = {}) => JSON.stringify({ schema: 2, t_s, source: 'sim', ...extra });

test('connecting until the stream opens, then stale until a sample comes', () => {
  const { stream, sources } = rig();
  stream.open();
  assert.equal(stream.poll().state, 'connecting');
  assert.equal(sources[0].url, '/events');
  sources[0].opened();
  assert.equal(stream.poll().state, 'stale');
  sources[0].message(sample(0));
  assert.equal(stream.poll().state, 'live');
});

test('stale when no sample comes for more than half a second, although heartbeats do', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].opened();
  sources[0].message(sample(0));
  clock.t = STALE_AFTER_MS - 1;
  assert.equal(stream.poll().state, 'live');
  clock.t = STALE_AFTER_MS + 1;
  sources[0].heartbeat();
  assert.equal(stream.heartbeats, 1);
  const s = stream.poll();
  assert.equal(s.state, 'stale');
  assert.match(s.detail, /no new sample for 0\.5 s/);
  sources[0].message(sample(1));
  assert.equal(stream.poll().state, 'live');
});

test('stale when the producer marks its sample stale', () => {
  const { stream, sources } = rig();
  stream.open();
  sources[0].opened();
  sources[0].message(sample(0, { stale: true }));
  assert.equal(stream.poll().state, 'stale');
  assert.match(stream.poll().detail, /sim says its reading is old/);
});

test('disconnected when the connection drops, live again once it reopens and samples flow', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].opened();
  sources[0].message(sample(0));
  sources[0].lost();  // EventSource retries by itself
  assert.equal(stream.poll().state, 'disconnected');
  clock.t = 1000;
  assert.equal(stream.poll().state, 'disconnected');
  assert.equal(sources.length, 1, 'the browser reconnects this one itself');
  sources[0].opened();
  assert.equal(stream.poll().state, 'stale');
  sources[0].message(sample(1));
  assert.equal(stream.poll().state, 'live');
  assert.equal(stream.connections, 2);
});

test('a server that goes silent (no heartbeat either) counts as disconnected and is reopened', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].opened();
  sources[0].message(sample(0));
  clock.t = SILENT_AFTER_MS + 1;
  assert.equal(stream.status().state, 'disconnected');
  stream.poll();
  assert.equal(sources.length, 2);
  assert.ok(sources[0].closed);
  assert.equal(stream.poll().state, 'disconnected');
  sources[1].opened();
  sources[1].message(sample(5));
  assert.equal(stream.poll().state, 'live');
});

test('a stream the browser gave up on (an HTTP error) is reopened after a pause', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].gaveUp();
  assert.equal(stream.poll().state, 'disconnected');
  clock.t = REOPEN_AFTER_MS - 1;
  stream.poll();
  assert.equal(sources.length, 1);
  clock.t = REOPEN_AFTER_MS;
  stream.poll();
  assert.equal(sources.length, 2);
});

test('samples of another schema or not JSON are counted and not shown', () => {
  const { stream, sources, seen } = rig();
  stream.open();
  sources[0].opened();
  sources[0].message('not json');
  sources[0].message(JSON.stringify({ schema: 1, t_s: 1 }));
  sources[0].message('null');
  assert.equal(stream.rejected, 3);
  assert.equal(stream.latest, null);
  assert.equal(seen.length, 0);
});

test('a replaced source is ignored', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].opened();
  clock.t = SILENT_AFTER_MS + 1;
  stream.poll();  // reopens
  sources[0].message(sample(9));
  assert.equal(stream.samplesReceived, 0);
});

test('the sample rate counts the last second', () => {
  const { stream, sources, clock } = rig();
  stream.open();
  sources[0].opened();
  for (let i = 0; i < 100; i += 1) {
    clock.t = i * 20;  // 50 Hz for 2 s
    sources[0].message(sample(i / 50));
  }
  assert.equal(stream.rateHz(), 51);  // arrivals within 1000 ms inclusive
});

test('history keeps the last window and leaves gaps at pauses and wraps', () => {
  const h = new History(['a']);
  for (let i = 0; i <= 300; i += 1) h.push(i * 0.05, [i]);  // 15 s at 20 Hz
  const [t, a] = h.data();
  assert.ok(t[0] >= 15 - WINDOW_S - 1 - 1e-9);
  assert.equal(t[t.length - 1], 15);
  assert.equal(a[a.length - 1], 300);
  h.clear();
  h.push(0, [170]);
  h.push(0.05, [-175]);  // wrapped round: a gap
  h.push(0.1, [-170]);
  assert.deepEqual(h.data()[1], [170, null, -170]);
  h.clear();
  h.push(0, [1]);
  h.push(GAP_S + 0.1, [2]);  // a pause: a null point between
  assert.deepEqual(h.data()[1], [1, null, 2]);
  assert.equal(h.data()[0].length, 3);
  h.push(0.2, [3]);  // time going back: a new producer
  assert.deepEqual(h.data(), [[0.2], [3]]);
  h.push(0.25, [null]);
  h.push(0.3, [NaN]);
  assert.deepEqual(h.data()[1], [3, null, null]);
});

test('numbers: one decimal, a real minus, no negative zero, a dash for nothing', () => {
  assert.equal(formatDeg(12.34), '12.3');
  assert.equal(formatDeg(-12.36), '\u221212.4');
  assert.equal(formatDeg(-0.04), '0.0');
  assert.equal(formatDeg(0), '0.0');
  assert.equal(formatDeg(null), '—');
  assert.equal(formatDeg(undefined), '—');
  assert.equal(formatDeg(NaN), '—');
  assert.equal(formatDeg(0.70710678, 3), '0.707');
});

test('plot axes: ticks at -90, 0, 90 and 180 deg, the range widened by quarter turns', () => {
  assert.deepEqual(DEFAULT_RANGE_DEG, [-90, 180]);
  assert.deepEqual(angleRange(undefined, undefined), [-90, 180]);
  assert.deepEqual(angleRange(0, 90), [-90, 180]);
  assert.deepEqual(angleTicks(...angleRange(0, 90)), [-90, 0, 90, 180]);
  // Data beyond the default: whole quarter turns more, still ticked at 90s.
  assert.deepEqual(angleRange(-170, 175), [-180, 180]);
  assert.deepEqual(angleTicks(-180, 180), [-180, -90, 0, 90, 180]);
  assert.deepEqual(angleRange(-90.0001, 180.0001), [-180, 270]);
  // A range that is not whole quarter turns (uPlot may hand one over): the
  // multiples of 90 inside it, never -0.
  assert.deepEqual(angleTicks(-45, 100), [0, 90]);
  assert.ok(angleTicks(-45, 100).every((v) => !Object.is(v, -0)));
});

// A mirror's report as docs/MIRROR.md ("JSON") documents it, written out
// by hand from that description.
function mirrorReport(overrides = {}) {
  const arm = (w, x) => ({
    q_thorax_humerus: [w, x, 0, 0],
    isb: { plane_deg: 10, elevation_deg: 20, axial_deg: -5, singular: false },
    swing_spin: { swing_deg: 20, spin_deg: -5, spin_defined: true },
  });
  return {
    schema: 2, event: 'mirror', t_s: 3.5, state: 'following', hold_reason: 'none', controller: 'idle',
    clamped: false, clamp_distance_deg: 0, damped_ik: false, error_deg: 0.9, lag_s: 0.03, age_s: 0.004,
    student: arm(0.8, 0.6), model: { ...arm(1, 0), joints_deg: [1, 2, 3] }, ...overrides,
  };
}

test('mirror: a report is told from a readout sample by its fields', () => {
  assert.equal(isMirrorEvent(mirrorReport()), true);
  assert.equal(isMirrorEvent(mirrorReport({ student: null })), true);  // before the student's first sample
  // A readout, demo or replay sample (docs/JSON.md): no event, the arm at the top.
  const readout = { schema: 2, t_s: 1, q_thorax_humerus: [1, 0, 0, 0], isb: {}, swing_spin: {} };
  assert.equal(isMirrorEvent(readout), false);
  assert.equal(isMirrorEvent({ ...readout, event: 'mirror' }), false);  // no model arm
  assert.equal(isMirrorEvent(mirrorReport({ model: { q_thorax_humerus: [1, 0, 0] } })), false);
  assert.equal(isMirrorEvent(mirrorReport({ event: 'summary' })), false);
  assert.equal(isMirrorEvent(null), false);
});

test('mirror: each arm as the readout sample the panel and the scene read', () => {
  const r = mirrorReport();
  const model = armSample(r, 'model');
  assert.deepEqual(model.q_thorax_humerus, [1, 0, 0, 0]);
  assert.equal(model.t_s, 3.5);
  assert.equal(model.schema, 2);
  assert.equal(model.isb.elevation_deg, 20);
  assert.deepEqual(armSample(r, 'student').q_thorax_humerus, [0.8, 0.6, 0, 0]);
  assert.equal(armSample(mirrorReport({ student: null }), 'student'), null);
});

test('mirror: the state in the terminal\'s words', () => {
  assert.deepEqual(mirrorState(mirrorReport()), { text: 'following', level: 'ok' });
  assert.deepEqual(mirrorState(mirrorReport({ clamped: true, clamp_distance_deg: 12.34 })),
    { text: 'CLAMPED 12.3 deg', level: 'warn' });
  assert.deepEqual(mirrorState(mirrorReport({ state: 'holding', hold_reason: 'stale_sensor' })),
    { text: 'HOLDING (stale_sensor)', level: 'bad' });
  assert.equal(mirrorState(mirrorReport({ state: 'waiting_for_sample' })).text, 'waiting for the sensor');
  assert.match(mirrorState(mirrorReport({ state: 'waiting_for_key' })).text, /^WAITING: press Enter/);
  assert.equal(mirrorState(mirrorReport({ state: 'stopped' })).level, 'bad');
  assert.equal(mirrorState(mirrorReport({ state: 'fault' })).text, 'FAULT');
});

test('mirror: the error plot\'s axis from 0 to a round top above the largest error', () => {
  assert.deepEqual(errorRange(undefined, undefined), [0, 5]);
  assert.deepEqual(errorRange(0, 0.9), [0, 5]);
  assert.deepEqual(errorRange(0, 5), [0, 5]);
  assert.deepEqual(errorRange(0, 5.01), [0, 10]);
  assert.deepEqual(errorRange(0, 33), [0, 50]);
  assert.deepEqual(errorRange(0, 179), [0, 180]);
  assert.deepEqual(errorTicks(0, 5), [0, 1, 2, 3, 4, 5]);
  assert.deepEqual(errorTicks(0, 50), [0, 10, 20, 30, 40, 50]);
  assert.deepEqual(errorTicks(0, 180), [0, 30, 60, 90, 120, 150, 180]);
});
