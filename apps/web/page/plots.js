// Plots of the last WINDOW_S seconds (uPlot): the ISB angles, and swing and
// spin from hanging, against the samples' own time t_s.
import uPlot from 'uplot';
import { angleRange, angleTicks } from './axes.js';
import { History, WINDOW_S } from './history.js';

const AXIS = { stroke: '#cbd5e1', grid: { stroke: '#334155', width: 1 }, ticks: { stroke: '#475569' },
  font: '16px system-ui, sans-serif', labelFont: '16px system-ui, sans-serif' };

// A plot of a few series against t_s over the last WINDOW_S seconds; the y
// axis the angle axis (axes.js) unless `y` gives its own range and splits
// (functions of the data's min and max, as uPlot calls them).
export function makePlot(target, series, y = { range: angleRange, splits: angleTicks }) {
  const size = () => ({ width: Math.max(200, target.clientWidth), height: Math.max(160, target.clientHeight - 40) });
  const opts = {
    ...size(),
    scales: {
      x: { time: false, range: (u, min, max) => [max - WINDOW_S, max] },
      y: { range: (u, min, max) => y.range(min, max) },
    },
    axes: [
      { ...AXIS, label: 't (s)', values: (u, ticks) => ticks.map((v) => v.toFixed(0)) },
      { ...AXIS, label: 'deg', size: 60, splits: (u, axis, min, max) => y.splits(min, max),
        values: (u, ticks) => ticks.map((v) => v.toFixed(0)) },
    ],
    series: [{ label: 't (s)', value: (u, v) => (v === null ? '—' : v.toFixed(2)) },
      ...series.map((s) => ({ label: s.label, stroke: s.color, width: 3, spanGaps: false,
        value: (u, v) => (v === null ? '—' : v.toFixed(1)) }))],
    legend: { live: false },
    cursor: { show: false },
  };
  const plot = new uPlot(opts, [[], ...series.map(() => [])], target);
  new ResizeObserver(() => plot.setSize(size())).observe(target);
  return plot;
}

export class Plots {
  constructor(isbTarget, swingSpinTarget) {
    this.isb = new History(['plane', 'elevation', 'axial']);
    this.swingSpin = new History(['swing', 'spin']);
    this.isbPlot = makePlot(isbTarget, [
      { label: 'plane of elevation', color: '#c084fc' },
      { label: 'elevation', color: '#facc15' },
      { label: 'axial rotation', color: '#22d3ee' },
    ]);
    this.swingSpinPlot = makePlot(swingSpinTarget, [
      { label: 'swing', color: '#fb923c' },
      { label: 'spin', color: '#f472b6' },
    ]);
    this.dirty = false;
  }

  add(sample) {
    const isb = sample.isb ?? {};
    const ss = sample.swing_spin ?? {};
    this.isb.push(sample.t_s, [isb.plane_deg, isb.elevation_deg, isb.axial_deg]);
    this.swingSpin.push(sample.t_s, [ss.swing_deg, ss.spin_defined === false ? null : ss.spin_deg]);
    this.dirty = true;
  }

  // The y axes' ticks as drawn (uPlot's own record of them), per plot.
  yTicks() {
    return [this.isbPlot, this.swingSpinPlot].map((p) => (p.axes[1]._splits ?? []).slice());
  }

  draw() {
    if (!this.dirty) return;
    this.dirty = false;
    this.isbPlot.setData(this.isb.data());
    this.swingSpinPlot.setData(this.swingSpin.data());
  }
}
