// mecanum-sim explorer: the API's field paths in the student's words, for
// the messages next to the fields and in the status line.
import { $ } from './dom.js';
import { app } from './state.js';
import { ROBOT } from './models.js';
import { PROFILES } from './profiles.js';
import { humanDriveField, stepLimitHint } from './drive.js';

// Field paths inside a profile in the student's words, or null.
function humanProfileField(field) {
  for (const spec of Object.values(PROFILES)) {
    if (!field.startsWith(`${spec.prefix}.`)) continue;
    const rest = field.slice(spec.prefix.length);
    const col = (i) => (spec.columns[Number(i)] || { word: `column ${Number(i) + 1}` }).word;
    let m;
    if ((m = /^\.values\[(\d+)\]\[(\d+)\]$/.exec(rest))) return `${col(m[2])} at ${spec.knot} ${Number(m[1]) + 1}`;
    if ((m = /^\.values\[(\d+)\]$/.exec(rest))) return $(spec.select).value === 'constant' ? col(m[1]) : `${spec.knot} ${Number(m[1]) + 1}`;
    if ((m = /^\.t\[(\d+)\]$/.exec(rest))) return `the time of ${spec.knot} ${Number(m[1]) + 1}`;
    if ((m = /^\.(offset|amplitude|frequency|phase)\[(\d+)\]$/.exec(rest))) return `the ${m[1]} of ${col(m[2])}`;
    // the whole of a part: "drive.voltage.values", "drive.command.twist.type"
    const whole = { type: 'the type', t: `the ${spec.knot} times`, values: 'the values', offset: 'the offsets',
      amplitude: 'the amplitudes', frequency: 'the frequencies', phase: 'the phases' }[rest.slice(1)];
    if (whole) return `${whole} of ${profileWord(spec)}`;
  }
  return null;
}
// a profile as a whole, in the student's words
const profileWord = (spec) => (spec.prefix === 'torques' ? 'the wheel torques' : humanDriveField(spec.prefix) || spec.prefix);

// Field paths of the API in the student's words: "torques.values[1]" is
// "M2 (wheel 2)", "torques.t[2]" is "the time of knot 3",
// "drive.motor.stall_current" is "the motor's stall current".
export function humanField(field) {
  let m;
  const words = humanProfileField(field) || humanDriveField(field);
  if (words) return words;
  if ((m = /^robot\.(\w+)$/.exec(field))) { const r = ROBOT.find(([k]) => k === m[1]); return r ? `${r[0]} (${r[3]})` : field; }
  if ((m = /^initial\.(\w+)$/.exec(field))) return `initial ${m[1]}`;
  if ((m = /^solver\.(\w+)$/.exec(field))) return m[1];
  return DRIVE_PARTS[field] || field;
}
// Parts of a drive that drive.js's humanDriveField leaves unnamed.
const DRIVE_PARTS = { drive: 'the motors (Drive)', 'drive.command': 'the commanded velocity with speed control',
  'drive.command.controller': 'the speed controller (kp, ki, feedforward)', friction: 'the grip check' };

// The server's message with every field path in it in the student's words
// ("drive.motor.free_current must be less than drive.motor.stall_current").
const FIELD_PATH = /\b(?:torques|drive|friction|robot|initial|solver)(?:\.[A-Za-z_]\w*|\[\d+\])+/g;
export function humanMessage(e) {
  if (e.code === 'step_limit') return stepLimitHint(app.request);
  let msg = (e.message || '').replace(FIELD_PATH, (f) => humanField(f));
  // a bare part ("friction must be an object") is named only where it starts the message
  if (e.field && /^\w+$/.test(e.field) && msg.startsWith(`${e.field} `)) msg = humanField(e.field) + msg.slice(e.field.length);
  msg = msg.replace(/must be a number, not a string/, 'must be a number');
  return msg;
}
