// mecanum-sim explorer: which differences a divergence map resolves.
//
// The sweep reply carries an error bar with every cell (`error`, the same
// shape as `grid`; api/sweep_error.h): the solver's error in that cell's
// value, from second solves of each run (looser, then 1000x tighter where
// the bar could decide the cell's colour).  The map colours a cell
// only where its value exceeds RESOLVE_FACTOR times its own bar; below
// that the cell is "zero to solver accuracy", with its own bound.  When the
// cells' values all fit in one band of their bars (every interval
// value ± RESOLVE_FACTOR x bar shares a point), the map is "flat to solver
// accuracy": what differs from cell to cell is noise, and no pattern is
// drawn.
export const RESOLVE_FACTOR = 3;

export const cellBound = (e) => RESOLVE_FACTOR * e;
// v is zero to solver accuracy: within RESOLVE_FACTOR bars of 0
export const isZeroCell = (v, e) => Number.isFinite(v) && Number.isFinite(e) && v <= cellBound(e);
// What a zero cell's true gap is below: its value plus its bound (the
// bound covers the value's error, not the gap itself: a cell of
// 7.3e-6 +- 9.1e-6 m may truly be 1.0e-5 m).
export const zeroBelow = (v, e) => v + cellBound(e);

// The finite [value, bar] pairs of a grid and its error grid.
const pairs = (grid, error) => grid.flatMap((row, i) => row.map((v, j) => [v, error[i][j]]))
  .filter(([v, e]) => Number.isFinite(v) && Number.isFinite(e));

// {flat, lo, hi, bar}: lo..hi the values' range, bar the largest bound;
// flat when some value lies within every cell's bound of that cell's value
// and not every cell is zero to solver accuracy.
export function flatness(grid, error) {
  const p = pairs(grid, error);
  if (!p.length) return { flat: false };
  const top = Math.max(...p.map(([v, e]) => v - cellBound(e)));
  const bottom = Math.min(...p.map(([v, e]) => v + cellBound(e)));
  const allZero = p.every(([v, e]) => isZeroCell(v, e));
  return { flat: !allZero && top <= bottom, lo: Math.min(...p.map(([v]) => v)), hi: Math.max(...p.map(([v]) => v)),
    bar: Math.max(...p.map(([, e]) => cellBound(e))) };
}

// The largest "below" among a grid's zero cells (0 when none).
export function zeroBound(grid, error) {
  return pairs(grid, error).reduce((m, [v, e]) => (isZeroCell(v, e) ? Math.max(m, zeroBelow(v, e)) : m), 0);
}

// "0.167072 ± 4.4e-10": a value with as many digits as its bound resolves.
export function withBar(v, bound) {
  const digits = Math.max(2, Math.min(15, Math.ceil(Math.log10(Math.abs(v) / bound)) + 1));
  return `${v.toPrecision(Number.isFinite(digits) ? digits : 3)} ± ${bound.toPrecision(2)}`;
}
