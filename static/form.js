// mecanum-sim explorer: the scenario form, built, read into an API request
// and filled from one.
import { $, fieldEl, numberInput } from './dom.js';
import { ROBOT, INITIAL } from './models.js';
import { num } from './form_numbers.js';
import { readDrive, fillDrive } from './drive.js';

const TIME = [['t_end', 's', 4, 't_end'], ['samples', '', 1001, 'samples'],
  ['rtol', '', 1e-8, 'solver.rtol'], ['atol', '', 1e-10, 'solver.atol']];

export function buildStaticFields() {
  for (const [k, unit, def, help] of ROBOT)
    $('robot-fields').appendChild(numberInput(`robot.${k}`, def, `${k} – ${help}`, unit, `robot-${k}`));
  for (const [k, unit] of INITIAL)
    $('initial-fields').appendChild(numberInput(`initial.${k}`, 0, k, unit, `initial-${k}`));
  for (const [k, unit, def, field] of TIME)
    $('time-fields').appendChild(numberInput(field, def, k, unit, `time-${k}`));
}

export function readRequest() {
  const models = [...document.querySelectorAll('input[name=model]:checked')].map((c) => c.value);
  const req = { models };
  req.robot = {};
  for (const [k] of ROBOT) req.robot[k] = num(fieldEl(`robot.${k}`));
  req.initial = {};
  for (const [k] of INITIAL) req.initial[k] = num(fieldEl(`initial.${k}`));
  req.t_end = num(fieldEl('t_end'));
  req.samples = num(fieldEl('samples'));
  req.solver = { rtol: num(fieldEl('solver.rtol')), atol: num(fieldEl('solver.atol')), method: $('solver-method').value };
  readDrive(req); // torques, or a drive; and the grip check (drive.js)
  return req;
}

export function fillForm(req) {
  const models = req.models || [req.model || 'exact'];
  document.querySelectorAll('input[name=model]').forEach((c) => { c.checked = models.includes(c.value); });
  for (const [k, , def] of ROBOT) fieldEl(`robot.${k}`).value = (req.robot && req.robot[k] !== undefined) ? req.robot[k] : def;
  for (const [k] of INITIAL) fieldEl(`initial.${k}`).value = (req.initial && req.initial[k]) || 0;
  fieldEl('t_end').value = req.t_end;
  fieldEl('samples').value = req.samples || 501;
  const s = req.solver || {};
  fieldEl('solver.rtol').value = s.rtol || 1e-8;
  fieldEl('solver.atol').value = s.atol || 1e-10;
  $('solver-method').value = s.method || 'auto';
  fillDrive(req);
}
