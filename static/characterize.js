// mecanum-sim explorer: the feedforward constants a team would measure
// (issue 27).  "Measure kS, kV, kA" sends the form's robot and drive to
// POST /api/v1/characterize (SysId's ramp and step run on each model) and
// shows the reply as a table, with one sentence on how far the models'
// constants differ, computed from the reply.
import { $ } from './dom.js';
import { app } from './state.js';
import { MODELS, LABEL } from './models.js';
import { post, errorOf } from './api.js';
import { readRequest } from './form.js';
import { inputProblems } from './form_numbers.js';

const DIRECTIONS = ['forward', 'strafe', 'rotation'];
const fmt = (v) => (Math.abs(v) < 1e-4 ? v.toExponential(1) : v.toPrecision(5));

// The largest relative difference between the models of each constant kV,
// kA (kS is ~0 in every model: no static friction in the motor law).
export function modelSpread(reply) {
  const names = Object.keys(reply.models);
  let worst = 0;
  for (const d of DIRECTIONS)
    for (const k of ['kV', 'kA']) {
      const v = names.map((m) => reply.models[m][d][k]);
      const ref = Math.max(...v.map(Math.abs));
      worst = Math.max(worst, (Math.max(...v) - Math.min(...v)) / ref);
    }
  return { names, worst };
}

function verdict(reply) {
  const { names, worst } = modelSpread(reply);
  if (names.length < 2) return 'Tick more models to compare their constants.';
  const pct = (100 * worst).toPrecision(2);
  return worst < 1e-6
    ? `The ${names.length} models give the same constants (they differ by at most ${pct} %): these tests are pure ` +
      'translations and pure rotations from rest, where the pseudoinverse model moves exactly as the exact one ' +
      '((79), (88); its wheels too, (73), (75)). A team\'s SysId run cannot tell the models apart; they part only when ' +
      'the robot translates and turns at once.'
    : `The models' constants differ by up to ${pct} %.`;
}

function table(reply) {
  const u = reply.units;
  const rows = Object.keys(reply.models).flatMap((m) => DIRECTIONS.map((d) => {
    const f = reply.models[m][d];
    return `<tr><td>${LABEL[m]}</td><td>${d}</td><td>${fmt(f.kS)}</td><td>${fmt(f.kV)} ${u[d].kV}</td>` +
      `<td>${fmt(f.kA)} ${u[d].kA}</td><td>${f.r2.toFixed(6)}</td></tr>`;
  }));
  return '<table class="char-table"><thead><tr><th>model</th><th>direction</th><th>kS (V)</th><th>kV</th>' +
    `<th>kA</th><th>r²</th></tr></thead><tbody>${rows.join('')}</tbody></table>`;
}

async function measure() {
  const out = $('char-result'), say = $('char-status');
  inputProblems.clear();
  const req = readRequest();
  if (!req.drive) { say.textContent = 'Choose motor voltages or a commanded velocity first: the constants are the motors\'.'; return; }
  const body = { models: req.models.length ? req.models : MODELS, robot: req.robot, drive: req.drive, solver: req.solver };
  say.textContent = 'Running the ramp and the step for each model and direction…';
  const resp = await post('/api/v1/characterize', JSON.stringify(body), 'application/json', (t) => { say.textContent = t; });
  if (!resp.ok) {
    const e = await errorOf(resp);
    say.textContent = `The server refused: ${e.message}`;
    out.innerHTML = '';
    return;
  }
  const reply = await resp.json();
  out.innerHTML = table(reply);
  say.textContent = verdict(reply);
  app.characterization = reply; // for the browser test
}

export function initCharacterize() {
  $('char-run').addEventListener('click', () => { measure(); });
}
