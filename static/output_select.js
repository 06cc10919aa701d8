// mecanum-sim explorer: what the page asks the server to send back (the
// request's `output`, docs/api.md "Output"), and the exact reply when a
// download needs what the page did not ask for.
//
// SHOWN lists every series some part of the page reads from a reply: the
// plots (results.js, drive.js), the top view (robot_view.js), the notes
// (run_notes.js, path_shape.js, drive.js's slip note), the accuracy rules
// (accuracy.js, run_errors.js) and the browser tests that read
// app.response (notes24.test.mjs, which also reads v_xi and v_eta, asks
// for the exact reply with exactReply below).  A name a run does not have
// (F1 of the approximate models, V1 without a drive) is simply absent from
// it, so one list serves every scenario.  Not read anywhere: v_xi, v_eta,
// omega, M1..M4, psi_cmd, battery_energy, battery_loss.  A view that
// starts reading another series adds it here.
//
// Digits.  The page's runs keep shortest round-trip digits: the notes
// and accuracy rules read differences far below a pixel.  path_shape.js
// calls a path a line only if its tangent turns less than 1e-6 rad and a
// circle only within 1e-6 of its radius, run_errors.js compares two solves
// that agree to about rtol (1e-8..1e-12), and run_notes.js's wheel gaps and
// accuracy.js's "zero to solver accuracy" compare against 1000 rtol.  At 6
// digits Figure 6's straight lines read as a circle of radius 830 km and
// Figure 5's circle as a curve, at 8 Figure 6 is still a circle; 10 keep
// both (bench/bytes.py, bench/README.md section 20).  So `digits` is for a
// reply that is only drawn, where PLOT_DIGITS draws within a pixel.
//
// PLOT_DIGITS: a value v rounded to d significant digits is within
// 0.5 10^(1-d) |v|.  A plot at most PLOT_PX = 2000 px high (twice the
// laptop's 1000 px plots) draws v within a pixel when that is at most
// span / PLOT_PX, span being the axis's.  A line drawn as the difference of
// two rounded values (T - T(0)) is off by twice that; for |v| up to
// OFFSET_RATIO = 10 spans (a heading of 10 rad that changes by 1 rad):
// 2 x 0.5 10^(1-d) x 10 span <= span / 2000, d >= 1 + log10(20000) = 5.3: 6.
export const PLOT_PX = 2000;
export const OFFSET_RATIO = 10;
export const PLOT_DIGITS = Math.ceil(1 + Math.log10(PLOT_PX * OFFSET_RATIO));

import { post } from './api.js';

const W = [1, 2, 3, 4];
export const SHOWN = [
  't', 'x', 'y', 'psi', ...W.map((i) => `w${i}`), 'kinetic_energy', 'work', 'constraint_residual',
  ...W.map((i) => `V${i}`), ...W.map((i) => `I${i}`), 'electrical_energy', 'copper_loss', 'other_loss',
  ...W.map((i) => `w_ref${i}`), 'x_cmd', 'y_cmd', 'tracking_error', 'V_bus', 'I_battery',
  ...W.map((i) => `current_limited${i}`), ...W.map((i) => `F${i}`), ...W.map((i) => `mu_required${i}`),
];

// The `output` for a request the page sends: the series it reads, every
// digit unless `digits` is given (a reply that is only drawn: PLOT_DIGITS).
export function outputFor({ digits } = {}) {
  const out = { series: SHOWN };
  if (digits) out.digits = digits;
  return out;
}

// A sent body ({path, body} as compare.js keeps it) without its output:
// the request as the API answers it in full.
export function withoutOutput(sent) {
  const { output, ...rest } = JSON.parse(sent.body);
  return { path: sent.path, body: JSON.stringify(rest), trimmed: output !== undefined };
}

// The reply to `sent` with every series at every digit, for the downloads:
// the held one when nothing was left out, else the same request again
// without `output` (the solve is deterministic: the same run), asked once
// per held reply, so that every download of one run is the same file
// (wall times included) and costs the server one solve.
const exact = new WeakMap(); // held reply -> promise of its exact reply
export function exactReply(sent, held) {
  if (!sent) return Promise.resolve(held); // a reply the page did not ask for itself
  const full = withoutOutput(sent);
  if (!full.trimmed) return Promise.resolve(held);
  if (!exact.has(held)) {
    const asked = fetchExact(full, held);
    exact.set(held, asked);
    asked.catch(() => exact.delete(held)); // a failed ask is asked again by the next download
  }
  return exact.get(held);
}

async function fetchExact(full, held) {
  const resp = await post(full.path, full.body, undefined, () => {});
  if (!resp.ok) throw new Error(`the full reply for the download failed (HTTP ${resp.status})`);
  const data = await resp.json();
  const result = data.runs ? data : { reference: data.model, runs: { [data.model]: data }, divergence: {} };
  return Object.assign(result, { errors: held.errors });
}
