// mecanum-sim explorer: what the solver resolves, one rule for the time
// plots (results.js) and the divergence map (map.js).
//
// CVODE/ARKODE keep each step's local error under rtol * |y| + atol; over a
// run's thousands of steps the global error of these smooth solutions stays
// within NOISE_FACTOR times that (tests/test_invariants.c sees up to 300-3000
// x rtol on the energy balance).  A quantity whose largest size is below
// NOISE_FACTOR * (rtol * scale + atol), scale being the size of what it is
// computed from, is drawn as zero on an axis that says so: a pico-radian
// "curve" is the solver's noise, not a result.  rtol and atol are the ones
// that ran (a run's stats), not the ones asked for: `auto` may tighten them.
export const NOISE_FACTOR = 1000;
export const maxAbs = (a) => a.reduce((m, v) => Math.max(m, Math.abs(v)), 0);
export const noiseFloor = (run, scale) => NOISE_FACTOR * (run.stats.rtol * scale + run.stats.atol);
export const displacement = (s) => s.x.map((x, k) => Math.hypot(x - s.x[0], s.y[k] - s.y[0]));

// values, or zeros (and the floor) when every one of them is below the floor
export function resolved(values, floor, offset = 0) {
  const zero = maxAbs(values.map((v) => v - offset)) <= floor;
  return { y: zero ? values.map(() => offset) : values, zero, floor };
}

// The floor of a map metric (api/sweep.h) for one pair of runs, the
// reference's tolerances and the scale the time plots use for the same
// quantity: the larger displacement of the two centres of mass for the
// position gaps, the larger |psi| for the heading gap, the largest wheel
// speed for the wheel-speed gap.
export function metricFloor(metric, ref, other) {
  const both = [ref.series, other.series];
  const scale = {
    final_position: () => Math.max(...both.map((s) => maxAbs(displacement(s)))),
    max_position: () => Math.max(...both.map((s) => maxAbs(displacement(s)))),
    max_heading: () => Math.max(...both.map((s) => maxAbs(s.psi))),
    final_wheel_speed: () => Math.max(...both.flatMap((s) => [1, 2, 3, 4].map((i) => maxAbs(s[`w${i}`])))),
  }[metric];
  return noiseFloor(ref, scale());
}
