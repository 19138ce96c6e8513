// The plots' angle axes: the range and the ticks, at the angles that mean
// something for the arm (0 hanging or neutral, 90 horizontal or a quarter
// turn, 180 overhead, -90 the other way), not wherever a round number
// falls. Pure functions (tested in Node).

export const TICK_STEP_DEG = 90;
// Always shown, whatever the data: the range the arm covers most of the time.
export const DEFAULT_RANGE_DEG = [-90, 180];

// The y range for data between min and max (either may be missing):
// the default range, widened to whole steps of 90 deg when the data go
// beyond it.
export function angleRange(min, max) {
  const lo = Math.min(DEFAULT_RANGE_DEG[0], Number.isFinite(min) ? min : DEFAULT_RANGE_DEG[0]);
  const hi = Math.max(DEFAULT_RANGE_DEG[1], Number.isFinite(max) ? max : DEFAULT_RANGE_DEG[1]);
  return [Math.floor(lo / TICK_STEP_DEG) * TICK_STEP_DEG, Math.ceil(hi / TICK_STEP_DEG) * TICK_STEP_DEG];
}

// The ticks of a range: every multiple of 90 deg within it, ends included.
export function angleTicks(min, max) {
  const ticks = [];
  for (let v = Math.ceil(min / TICK_STEP_DEG) * TICK_STEP_DEG; v <= max + 1e-9; v += TICK_STEP_DEG) {
    ticks.push(v === 0 ? 0 : v);  // never -0
  }
  return ticks;
}
