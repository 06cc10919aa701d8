// mecanum-sim explorer: the comparison's solver error, estimated as the
// divergence map's cells are (api/sweep_error.h, map_noise.js): the same
// compare solved again with the method that ran, at 10x its tolerances, on
// every d-th sample (d <= 10 dividing samples - 1).  A run's error in r
// and in psi is its largest difference to that second solve, plus rounding;
// a gap between two runs is "zero to solver accuracy" below GAP_FACTOR
// times the sum of their errors (the map's 3 x bar, bar = sum / 2).  The
// second solve is the less accurate one, so this overstates the error;
// against rtol 1e-12 runs the map's bars came out 0.75x-4e6x the true error
// (tests/test_sweep_error.c), never the 100-10000x of a tolerance rule.
import { toJSON } from './scenario.js';
import { post } from './api.js';

export const LOOSEN = 10;
export const GAP_FACTOR = 1.5;
const ROUNDING = 64 * Number.EPSILON;

function stride(samples) {
  for (let d = 10; d >= 2; d--) if ((samples - 1) % d === 0) return d;
  return 1;
}

// {r, psi}: run a's largest difference to b (b on every d-th sample of a).
function runError(a, b, d) {
  let r = 0, psi = 0, size = 0, turn = 0;
  for (let k = 0; k < b.t.length; k++) {
    const j = k * d;
    r = Math.max(r, Math.hypot(a.x[j] - b.x[k], a.y[j] - b.y[k]));
    psi = Math.max(psi, Math.abs(a.psi[j] - b.psi[k]));
    size = Math.max(size, Math.hypot(a.x[j], a.y[j]));
    turn = Math.max(turn, Math.abs(a.psi[j]));
  }
  return { r: r + ROUNDING * size, psi: psi + ROUNDING * turn };
}

// Each run's error {r, psi} by model, or null when it cannot be estimated
// (one model, models that ran different methods, or the second solve failed).
export async function runErrors(req, result) {
  const runs = Object.values(result.runs);
  if (runs.length < 2 || runs.some((r) => r.stats.method !== runs[0].stats.method)) return null;
  const n = runs[0].series.t.length, d = stride(n), st = runs[0].stats;
  const loose = { ...req, samples: (n - 1) / d + 1,
    solver: { ...(req.solver || {}), method: st.method, rtol: Math.min(1e-2, LOOSEN * st.rtol), atol: Math.min(1, LOOSEN * st.atol) },
    output: { series: ['t', 'x', 'y', 'psi'], divergence: false } }; // what runError reads, every digit
  try {
    const resp = await post('/api/v1/compare', toJSON(loose), undefined, () => {});
    if (!resp.ok) return null;
    const other = await resp.json();
    return Object.fromEntries(Object.entries(result.runs).map(([m, r]) => [m, runError(r.series, other.runs[m].series, d)]));
  } catch {
    return null;
  }
}

// The bound below which the gap between ref and m is zero to solver accuracy.
export const gapBound = (errors, ref, m, q) => GAP_FACTOR * (errors[ref][q] + errors[m][q]);
