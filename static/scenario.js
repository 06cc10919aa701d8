// mecanum-sim explorer: a scenario as the server and a shared link carry
// it: only what differs from the defaults, JSON that keeps a NaN visible,
// and base64url for the URL's #scenario= and #map= parts.
import { ROBOT, INITIAL } from './models.js';
import { compactDrive } from './drive.js';

// Only what differs from the defaults goes to the server and into the URL.
export function compactRequest(req) {
  const out = { models: req.models };
  compactDrive(req, out); // torques or drive, friction
  out.t_end = req.t_end; out.samples = req.samples;
  const robot = {};
  for (const [k, , def] of ROBOT) if (req.robot[k] !== def) robot[k] = req.robot[k];
  if (Object.keys(robot).length) out.robot = robot;
  const initial = {};
  for (const [k] of INITIAL) if (req.initial[k] !== 0) initial[k] = req.initial[k];
  if (Object.keys(initial).length) out.initial = initial;
  const solver = {};
  if (req.solver.rtol !== 1e-8) solver.rtol = req.solver.rtol;
  if (req.solver.atol !== 1e-10) solver.atol = req.solver.atol;
  if (req.solver.method !== 'auto') solver.method = req.solver.method;
  if (Object.keys(solver).length) out.solver = solver;
  return out;
}

// NaN cannot travel in JSON: send it as a string so the server names the field.
export const toJSON = (req) => JSON.stringify(req, (k, v) => (typeof v === 'number' && !Number.isFinite(v) ? String(v) : v));

export function encodeScenario(req) {
  const bytes = new TextEncoder().encode(toJSON(req));
  let bin = '';
  bytes.forEach((b) => { bin += String.fromCharCode(b); });
  return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

export function decodeScenario(s) {
  const bin = atob(s.replace(/-/g, '+').replace(/_/g, '/'));
  return JSON.parse(new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0))));
}
