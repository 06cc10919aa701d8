// mecanum-sim explorer: a pinned run's scenario in words, as it differs
// from the run shown (pin.js): "M2 = 0.25 N m", "t_end = 4 s", "no grip
// check".  Both requests are the page's compact ones (scenario.js: the
// defaults left out), so the robot, the initial state and the solver are
// filled with their defaults before they are compared.
import { ROBOT, INITIAL } from './models.js';
import { MOTOR } from './drive.js';

// A profile's columns: torques M1..M4, voltages V1..V4, the twist [v_xi, v_eta, omega].
const COLUMNS = { torques: [['M1', 'N m'], ['M2', 'N m'], ['M3', 'N m'], ['M4', 'N m']],
  voltage: [['V1', 'V'], ['V2', 'V'], ['V3', 'V'], ['V4', 'V']],
  twist: [['v_ξ', 'm/s'], ['v_η', 'm/s'], ['ω', 'rad/s']] };
const UNIT = { ...Object.fromEntries([...ROBOT, ...INITIAL, ...MOTOR].map(([k, u]) => [k, u])),
  t_end: 's', kp: 'V s/rad', ki: 'V/rad', battery_voltage: 'V', period: 's', g: 'm/s²', gear_ratio: '', efficiency: '' };
const SOLVER = { rtol: 1e-8, atol: 1e-10, method: 'auto' };

// The parts of a request that are compared, defaults filled in.
function filled(r) {
  return { models: r.models, drive: r.drive ? (r.drive.command ? 'command' : 'voltage') : 'torques',
    torques: r.torques, motors: r.drive, friction: r.friction,
    robot: Object.fromEntries(ROBOT.map(([k, , def]) => [k, r.robot && r.robot[k] !== undefined ? r.robot[k] : def])),
    initial: Object.fromEntries(INITIAL.map(([k]) => [k, (r.initial && r.initial[k]) || 0])),
    t_end: r.t_end, samples: r.samples, solver: { ...SOLVER, ...(r.solver || {}) } };
}

const list = (a) => `(${a.join(', ')})`;
// a whole profile in a few words: "constant (0.05, 0.25, -0.05, 0.2) N m", "sine", "piecewise linear"
const profileWords = (p, unit) => (p.type === 'constant' ? `constant ${list(p.values)}${unit ? ` ${unit}` : ''}` : p.type.replace('_', ' '));

// A leaf's words from its path in the filled request, with the pinned value v.
function leafWords(path, v) {
  const key = path[path.length - 1], where = path.includes('twist') ? 'twist' : path.includes('voltage') ? 'voltage' : path[0] === 'torques' ? 'torques' : null;
  if (where && typeof key === 'number') {
    const cols = COLUMNS[where], knot = path.length >= 3 && typeof path[path.length - 2] === 'number' ? path[path.length - 2] : null;
    const part = path.find((p) => ['offset', 'amplitude', 'frequency', 'phase'].includes(p));
    if (path.includes('t')) return `knot ${key + 1} at t = ${v} s`;
    const [name, unit] = cols[key] || [`column ${key + 1}`, ''];
    return `${name}${part ? ` ${part}` : ''}${knot !== null ? ` at knot ${knot + 1}` : ''} = ${v}${part === 'frequency' ? ' Hz' : part === 'phase' ? ' rad' : unit ? ` ${unit}` : ''}`;
  }
  if (key === 'samples') return `${v} samples`;
  if (key === 'models') return `models: ${v.join(', ')}`;
  if (key === 'drive') return { torques: 'given torques', voltage: 'motor voltages', command: 'commanded velocity' }[v];
  if (path[0] === 'friction' && path.length === 1) return v ? `grip check μ = ${v.mu}` : 'no grip check';
  const name = key === 'mu' ? 'μ' : key;
  if (v === undefined) return `no ${name}`;
  if (typeof v === 'object') return `${name} ${JSON.stringify(v)}`;
  return `${name} = ${v}${UNIT[key] ? ` ${UNIT[key]}` : ''}`;
}

const isObject = (v) => v !== null && typeof v === 'object';
const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);

// Every difference of pinned value a against shown value b under path, in words.
function differences(a, b, path, out) {
  if (same(a, b)) return;
  const profile = isObject(a) && 'type' in a;
  if (profile && isObject(b) && a.type !== b.type) {
    const unit = COLUMNS[path.includes('twist') ? 'twist' : path.includes('voltage') ? 'voltage' : 'torques'][0][1];
    out.push(`${path[path.length - 1]} ${profileWords(a, path.includes('twist') ? '' : unit)}`);
  } else if (Array.isArray(a) && Array.isArray(b) && a.length === b.length && path[path.length - 1] !== 'models') {
    a.forEach((v, k) => differences(v, b[k], [...path, k], out));
  } else if (isObject(a) && !Array.isArray(a) && isObject(b) && !Array.isArray(b) && path[0] !== 'friction') {
    for (const k of new Set([...Object.keys(a), ...Object.keys(b)])) differences(a[k], b[k], [...path, k], out);
  } else {
    out.push(leafWords(path, a));
  }
}

// The pinned request's differences from the shown one, in words, the drive
// first (a different drive kind is named once, not field by field).
export function pinnedDifferences(pinned, shown) {
  const a = filled(pinned), b = filled(shown), out = [];
  if (a.drive !== b.drive) {
    out.push(`${leafWords(['drive'], a.drive)}${a.drive === 'torques' ? ` ${profileWords(a.torques, 'N m')}` : ''}`);
  } else {
    differences(a.torques, b.torques, ['torques'], out);
    differences(a.motors, b.motors, ['drive'], out);
  }
  for (const k of ['friction', 'robot', 'initial', 't_end', 'samples', 'solver', 'models']) differences(a[k], b[k], [k], out);
  return out;
}

// The short form for a legend: "pinned: Figures 4 and 5, M1 = 0.05 N m, ...,
// and 3 more", at most `most` differences; "(same scenario)" when none.
export function pinnedShort(name, diffs, most = 3) {
  if (!diffs.length) return `pinned: ${name} (same scenario)`;
  const more = diffs.length - most;
  return `pinned: ${name}, ${diffs.slice(0, most).join(', ')}${more > 0 ? `, and ${more} more` : ''}`;
}

// A legend entry wrapped at commas into lines of about `width` characters
// (Plotly draws <br> as a line break): a phone's plot is about 45 wide.
export function wrapLegend(text, width = 42) {
  const lines = [];
  for (const part of text.split(', ')) {
    const last = lines.length - 1;
    if (last >= 0 && lines[last].length + part.length + 2 <= width) lines[last] += `, ${part}`;
    else lines.push(part);
  }
  return lines.join(',<br>');
}
