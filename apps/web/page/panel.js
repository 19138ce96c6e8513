// The numeric panel: the latest sample's angles in large type.

const MINUS = '\u2212';

// One decimal, a real minus sign, no "-0.0"; a dash for a missing value.
export function formatDeg(value, digits = 1) {
  if (value === null || value === undefined || !Number.isFinite(value)) return '—';
  const text = Math.abs(value).toFixed(digits);
  const zero = Number(text) === 0;
  return (value < 0 && !zero ? MINUS : '') + text;
}

export function formatNumber(value, digits) {
  return formatDeg(value, digits);
}

export class Panel {
  constructor(doc = document) {
    const get = (id) => doc.getElementById(id);
    this.el = {
      plane: get('isb-plane'),
      elevation: get('isb-elevation'),
      axial: get('isb-axial'),
      isbNote: get('isb-note'),
      swing: get('swing'),
      spin: get('spin'),
      spinNote: get('spin-note'),
      quaternion: get('quaternion'),
      helical: get('helical'),
      source: get('source'),
      time: get('time'),
      rate: get('rate'),
      calibrated: get('calibrated'),
    };
    this.shown = null;  // the sample on display
  }

  show(sample, rateHz) {
    const { el } = this;
    const isb = sample.isb ?? {};
    const ss = sample.swing_spin ?? {};
    this.setValue(el.plane, isb.plane_deg, isb.singular);
    this.setValue(el.elevation, isb.elevation_deg, false);
    this.setValue(el.axial, isb.axial_deg, isb.singular);
    if (isb.singular) {
      const which = isb.singularity === 'arm_overhead'
        ? `overhead: only axial ${MINUS} plane is defined`
        : 'at the side: only plane + axial is defined';
      el.isbNote.textContent = `Arm ${which} (${formatDeg(isb.defined_deg)}°).`;
    } else {
      el.isbNote.textContent = '';
    }
    this.setValue(el.swing, ss.swing_deg, false);
    this.setValue(el.spin, ss.spin_defined === false ? null : ss.spin_deg, false);
    el.spinNote.textContent = ss.spin_defined === false
      ? 'A half-turn swing: the spin is not defined here.' : '';
    const q = sample.q_thorax_humerus;
    el.quaternion.textContent = Array.isArray(q) ? q.map((v) => formatNumber(v, 3)).join(', ') : '—';
    el.helical.textContent = sample.helical ? `${formatDeg(sample.helical.angle_deg)}°` : '—';
    el.source.textContent = sample.source_description || sample.source || '—';
    el.time.textContent = Number.isFinite(sample.t_s) ? `${sample.t_s.toFixed(2)} s` : '—';
    el.rate.textContent = `${rateHz} samples/s`;
    el.calibrated.textContent = sample.calibrated === undefined ? '—'
      : (sample.calibrated ? 'yes' : 'no (nominal mounting)');
    this.shown = sample;
  }

  setValue(output, value, dim) {
    output.textContent = formatDeg(value);
    output.dataset.value = value === null || value === undefined ? '' : String(value);
    output.classList.toggle('undefined', Boolean(dim) || value === null || value === undefined);
  }
}
