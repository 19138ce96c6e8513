// Mirror mode (`swingspin mirror --web`): the page gets the mirror's report,
// the same object as `swingspin mirror --json` prints (docs/MIRROR.md,
// "JSON"): {"event": "mirror", t_s, state, hold_reason, clamped,
// clamp_distance_deg, error_deg, lag_s, "student": {q_thorax_humerus, isb,
// swing_spin} or null, "model": {q_thorax_humerus, isb, swing_spin,
// joints_deg}}. The page tells it from a readout sample by those fields; a
// readout, demo or replay sample shows as before.
//
// In mirror mode the model's arm is the solid arm (its numbers in the
// panel, its angles in the plots, its elbow's path), the student's arm the
// ghost, and the tracking error gets its own plot. The pure functions are
// tested in Node (tests/web/page_logic.test.mjs).
import { formatDeg } from './panel.js';
import { History } from './history.js';

const isArm = (a) => a !== null && typeof a === 'object' && Array.isArray(a.q_thorax_humerus) &&
  a.q_thorax_humerus.length === 4 && a.q_thorax_humerus.every(Number.isFinite);

// True for a mirror report: the event's name and the model's arm.
export function isMirrorEvent(sample) {
  return sample !== null && typeof sample === 'object' && sample.event === 'mirror' &&
    isArm(sample.model);
}

// One arm of a mirror report as a readout sample (the fields the panel,
// the scene and the plots read), or null when the report has none.
export function armSample(report, which) {
  const arm = report[which];
  if (!isArm(arm)) return null;
  return {
    schema: report.schema,
    t_s: report.t_s,
    q_thorax_humerus: arm.q_thorax_humerus,
    isb: arm.isb,
    swing_spin: arm.swing_spin,
    source_description: which === 'model' ? 'mirror: the model (solid arm)' : 'mirror: the student (ghost)',
  };
}

// The state as the terminal words it (apps/swingspin/mirror_cmd.cpp), and
// a class for its colour: ok, warn (clamped, waiting), bad (holding,
// stopped, fault).
export function mirrorState(report) {
  switch (report.state) {
    case 'waiting_for_sample': return { text: 'waiting for the sensor', level: 'warn' };
    case 'following':
      return report.clamped
        ? { text: `CLAMPED ${formatDeg(report.clamp_distance_deg)} deg`, level: 'warn' }
        : { text: 'following', level: 'ok' };
    case 'holding': return { text: `HOLDING (${report.hold_reason ?? 'unknown'})`, level: 'bad' };
    case 'waiting_for_key': return { text: 'WAITING: press Enter in the terminal to follow', level: 'warn' };
    case 'stopped': return { text: 'STOPPED (e-stop)', level: 'bad' };
    case 'fault': return { text: 'FAULT', level: 'bad' };
    default: return { text: String(report.state ?? '—'), level: 'warn' };
  }
}

// The error plot's y axis: from 0 to the first of these at or above the
// largest error, with its ticks' step.
const ERROR_TOPS_DEG = [[5, 1], [10, 2], [20, 5], [50, 10], [100, 20], [180, 30]];

export function errorRange(min, max) {
  const m = Number.isFinite(max) ? max : 0;
  const top = ERROR_TOPS_DEG.find(([t]) => m <= t) ?? ERROR_TOPS_DEG[ERROR_TOPS_DEG.length - 1];
  return [0, top[0]];
}

export function errorTicks(min, max) {
  const top = ERROR_TOPS_DEG.find(([t]) => t >= max - 1e-9) ?? ERROR_TOPS_DEG[ERROR_TOPS_DEG.length - 1];
  const ticks = [];
  for (let v = 0; v <= max + 1e-9; v += top[1]) ticks.push(v);
  return ticks;
}

const ISB_TEXT = (isb) => (isb
  ? [isb.plane_deg, isb.elevation_deg, isb.axial_deg].map((v) => formatDeg(v)).join(', ') : '—');

// The mirror's panel (state, error, lag, the student's angles, the model's
// joints), the error plot (made at the first report: a readout page never
// has one) and the legend, shown only while reports come.
export class MirrorView {
  constructor(makePlot, doc = document) {
    const get = (id) => doc.getElementById(id);
    this.makePlot = makePlot;
    this.el = {
      box: get('mirror'),
      state: get('mirror-state'),
      error: get('mirror-error'),
      lag: get('mirror-lag'),
      studentIsb: get('mirror-student-isb'),
      studentSwingSpin: get('mirror-student-swing-spin'),
      joints: get('mirror-joints'),
      figure: get('mirror-error-figure'),
      plot: get('plot-mirror-error'),
      legend: get('mirror-legend'),
      title: get('numbers-title'),
    };
    this.titleText = this.el.title.textContent;
    this.history = new History(['error']);
    this.plot = null;
    this.dirty = false;
    this.active = false;
    this.shown = null;  // the report on display
  }

  // Every report as it arrives.
  add(report) {
    this.history.push(report.t_s, [report.error_deg]);
    this.dirty = true;
  }

  // The report to show (null: a readout sample came; hide the mirror's parts).
  show(report) {
    const { el } = this;
    const on = report !== null;
    if (on !== this.active) {
      this.active = on;
      el.box.hidden = !on;
      el.figure.hidden = !on;
      el.legend.hidden = !on;
      el.title.textContent = on ? 'Now: the model' : this.titleText;
      if (on && this.plot === null) {
        this.plot = this.makePlot(el.plot, [{ label: 'tracking error', color: '#f87171' }],
          { range: errorRange, splits: errorTicks });
      }
    }
    this.shown = report;
    if (!on) return;
    const state = mirrorState(report);
    el.state.textContent = state.text;
    el.state.dataset.level = state.level;
    el.error.textContent = formatDeg(report.error_deg);
    el.lag.textContent = Number.isFinite(report.lag_s) ? (1000 * report.lag_s).toFixed(0) : '—';
    const student = report.student;
    el.studentIsb.textContent = ISB_TEXT(student?.isb);
    const ss = student?.swing_spin;
    el.studentSwingSpin.textContent = ss
      ? `${formatDeg(ss.swing_deg)} / ${ss.spin_defined === false ? '—' : formatDeg(ss.spin_deg)}` : '—';
    el.joints.textContent = Array.isArray(report.model.joints_deg)
      ? report.model.joints_deg.map((v) => formatDeg(v)).join(', ') : '—';
  }

  // The plotted error, as drawn: [t_s, error_deg] (for the browser test).
  errorData() {
    const [t, e] = this.history.data();
    return { t: t.slice(), error: e.slice(), drawn: this.plot ? this.plot.data[1].length : 0 };
  }

  draw() {
    if (!this.dirty || this.plot === null) return;
    this.dirty = false;
    this.plot.setData(this.history.data());
  }
}
