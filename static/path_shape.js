// mecanum-sim explorer: what a centre of mass path is, read off its
// samples, so that a note calls a path a circle or a spiral only when the
// run draws one (run_notes.js).
//
// A path is
// - 'line'   when its tangent turns by less than LINE_TURN rad in all and
//            no sample is further than SHAPE_TOL x its length from the
//            chord (Figure 6: 1e-12 at rtol 1e-8);
// - 'circle' when a least-squares circle (Kasa's fit) holds every sample
//            within SHAPE_TOL x its radius: (98)'s circle is met to 1e-9,
//            while a motor run that bends onto a circle after its start
//            (preset 70: 2e-4) is not called one;
// - 'spiral' when its tangent turns SPIRAL_TURNS times round or more, the
//            mean radius of curvature shrinks from each full turn to the
//            next, and the last turn's is at most half the first's (Figure
//            4's exact path: 0.24, 0.14, 0.076 m).  Within a turn it wobbles
//            (the body's own spin), so whole turns are compared;
// - 'curve'  otherwise (no shape is claimed).
export const SHAPE_TOL = 1e-6;
export const LINE_TURN = 1e-6;
export const SPIRAL_TURNS = 2;

// The tangent's unwrapped angle at each sample (null where the path
// does not move), and the arc length up to it.
function tangents(s) {
  const ang = [null], arc = [0];
  for (let k = 1; k < s.x.length; k++) {
    const dx = s.x[k] - s.x[k - 1], dy = s.y[k] - s.y[k - 1], ds = Math.hypot(dx, dy);
    arc.push(arc[k - 1] + ds);
    const prev = ang.findLast((a) => a !== null);
    let a = ds > 0 ? Math.atan2(dy, dx) : null;
    if (a !== null && prev !== undefined) a = prev + (a - prev) - 2 * Math.PI * Math.round((a - prev) / (2 * Math.PI));
    ang.push(a);
  }
  return { ang, arc };
}

// {cx, cy, r, dev}: the least-squares circle x^2 + y^2 = A x + B y + C and
// its largest radial miss.
function circleFit(s) {
  const n = s.x.length, x0 = s.x[0], y0 = s.y[0]; // about the start: no cancellation far from the origin
  const m = [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]];
  for (let k = 0; k < n; k++) {
    const x = s.x[k] - x0, y = s.y[k] - y0, row = [x, y, 1], z = x * x + y * y;
    for (let i = 0; i < 3; i++) { for (let j = 0; j < 3; j++) m[i][j] += row[i] * row[j]; m[i][3] += row[i] * z; }
  }
  for (let i = 0; i < 3; i++) { // Gauss-Jordan with partial pivoting
    let p = i;
    for (let r = i + 1; r < 3; r++) if (Math.abs(m[r][i]) > Math.abs(m[p][i])) p = r;
    [m[i], m[p]] = [m[p], m[i]];
    if (m[i][i] === 0) return null;
    for (let r = 0; r < 3; r++) if (r !== i) { const f = m[r][i] / m[i][i]; for (let c = i; c < 4; c++) m[r][c] -= f * m[i][c]; }
  }
  const cx = m[0][3] / m[0][0] / 2, cy = m[1][3] / m[1][1] / 2, r = Math.sqrt(m[2][3] / m[2][2] + cx * cx + cy * cy);
  let dev = 0;
  for (let k = 0; k < n; k++) dev = Math.max(dev, Math.abs(Math.hypot(s.x[k] - x0 - cx, s.y[k] - y0 - cy) - r));
  return Number.isFinite(r) ? { cx: cx + x0, cy: cy + y0, r, dev } : null;
}

// The mean radius of curvature over each full turn of the tangent, from
// where the path starts to turn (arc length over angle turned).
function turnRadii(ang, arc) {
  const first = ang.findIndex((a) => a !== null);
  if (first < 0) return [];
  const a0 = ang[first], out = [];
  let from = first;
  for (let k = first + 1, n = 1; k < ang.length; k++) {
    if (ang[k] === null || Math.abs(ang[k] - a0) < n * 2 * Math.PI) continue;
    out.push((arc[k] - arc[from]) / Math.abs(ang[k] - ang[from]));
    from = k; n++;
  }
  return out;
}

// {kind, turns, radius?, from?, to?} for a path that moves (see above).
export function pathShape(s) {
  const { ang, arc } = tangents(s);
  const known = ang.filter((a) => a !== null);
  const turn = known.length ? known[known.length - 1] - known[0] : 0, n = s.x.length, len = arc[n - 1];
  const turns = turn / (2 * Math.PI);
  const cx = s.x[n - 1] - s.x[0], cy = s.y[n - 1] - s.y[0], chord = Math.hypot(cx, cy);
  let off = 0;
  for (let k = 0; k < n; k++) off = Math.max(off, Math.abs((s.x[k] - s.x[0]) * cy - (s.y[k] - s.y[0]) * cx) / (chord || 1));
  if (Math.abs(turn) < LINE_TURN && off <= SHAPE_TOL * len) return { kind: 'line', turns };
  const c = circleFit(s);
  if (c && c.dev <= SHAPE_TOL * c.r) return { kind: 'circle', turns, radius: c.r };
  const radii = turnRadii(ang, arc);
  if (radii.length >= SPIRAL_TURNS && radii.every((r, i) => i === 0 || r < radii[i - 1]) && radii[radii.length - 1] <= radii[0] / 2)
    return { kind: 'spiral', turns, from: radii[0], to: radii[radii.length - 1] };
  return { kind: 'curve', turns };
}
