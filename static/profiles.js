// mecanum-sim explorer: one editor for every profile the API takes (wheel
// torques, motor voltages, the commanded twist): a constant per column, a
// knot table (piecewise constant or linear) or, where allowed, sine parts.
//
// A PROFILE describes the columns in the student's words: `head` in the
// table, `label`/`unit` for constant boxes, `word` for messages, and the knot
// word.  `types`: the profile types a spec allows, PROFILE_TYPES unless it
// says; `example`: what a new profile of each type starts from.
import { $, fieldEl, numericInput, numberInput } from './dom.js';
import { num } from './form_numbers.js';

const PROFILE_TYPES = ['constant', 'piecewise_constant', 'piecewise_linear', 'sine'];

// four columns of one symbol, one per wheel: V1..V4
const wheelCols = (sym, unit, what) => [1, 2, 3, 4].map((i) =>
  ({ head: `${sym}${i}`, label: `${sym}${i}`, unit, word: `${sym}${i} (${what} of wheel M${i})` }));
export const PROFILES = {
  torques: {
    prefix: 'torques', editor: 'torque-editor', select: 'torque-type', rows: 'knot-rows', knot: 'knot', unit: 'N m',
    columns: [1, 2, 3, 4].map((i) => ({ head: `M${i}`, label: `M${i}`, unit: 'N m', word: `M${i} (wheel ${i})` })),
    example: { constant: [0, 0, 0, 0], knots: [[0.05, 0.05, 0.05, 0.05], [0.05, 0.25, -0.05, 0.2]], amplitude: 0.1 },
  },
  // a drive's (drive.js): the motor voltages, and the commanded twist
  'drive.voltage': {
    prefix: 'drive.voltage', editor: 'voltage-editor', select: 'voltage-type', rows: 'voltage-rows', knot: 'voltage knot',
    unit: 'V', columns: wheelCols('V', 'V', 'the motor voltage'), // every type, as torques
    example: { constant: [12, 10, 8, 11], knots: [[0, 0, 0, 0], [12, 12, 12, 12]], amplitude: 6 },
  },
  'drive.command.twist': {
    prefix: 'drive.command.twist', editor: 'twist-editor', select: 'twist-type', rows: 'twist-rows', knot: 'command knot',
    unit: '', types: ['constant', 'piecewise_constant', 'piecewise_linear'], columns: [ // no sine for a twist
      { head: 'v_ξ (m/s)', label: 'v_ξ forward', unit: 'm/s', word: 'v_ξ (the commanded forward speed)' },
      { head: 'v_η (m/s)', label: 'v_η to the left', unit: 'm/s', word: 'v_η (the commanded sideways speed)' },
      { head: 'ω (rad/s)', label: 'ω turning', unit: 'rad/s', word: 'ω (the commanded turn rate)' }],
    example: { constant: [1, 0, 0], knots: [[0, 0, 0], [1, 0, 0]], amplitude: 0 },
  },
};

function renderSineTable(ed, spec, profile) {
  const parts = ['offset', 'amplitude', 'frequency', 'phase'];
  const units = [spec.unit, spec.unit, 'Hz', 'rad'];
  const table = document.createElement('table'); table.className = 'knots sine';
  table.innerHTML = `<thead><tr><th>wheel</th>${parts.map((p, j) => `<th>${p} (${units[j]})</th>`).join('')}</tr></thead>`;
  const body = document.createElement('tbody');
  spec.columns.forEach((col, i) => {
    const tr = document.createElement('tr');
    tr.innerHTML = `<th scope="row">${col.head}</th>`;
    for (const p of parts) {
      const td = document.createElement('td');
      const input = document.createElement('input');
      numericInput(input);
      input.value = (profile[p] || spec.columns.map(() => 0))[i];
      input.dataset.field = `${spec.prefix}.${p}[${i}]`;
      input.setAttribute('aria-label', `${p} of ${col.label}`);
      td.appendChild(input); tr.appendChild(td);
    }
    body.appendChild(tr);
  });
  table.appendChild(body); ed.appendChild(table);
  ed.insertAdjacentHTML('beforeend', `<span class="field-error" data-for="${spec.prefix}.sine"></span>` +
    `<p class="hint">${spec.columns[0].head.replace(/\d$/, '')}<sub>i</sub> = offset + amplitude · sin(2π · frequency · t + phase)</p>`);
}

function renderKnotTable(ed, spec, profile) {
  const n = spec.columns.length;
  const table = document.createElement('table'); table.className = 'knots';
  table.innerHTML = `<thead><tr><th>t (s)</th>${spec.columns.map((c) => `<th>${c.head}</th>`).join('')}<th></th></tr></thead>`;
  const body = document.createElement('tbody'); body.id = spec.rows;
  const zeros = () => spec.columns.map(() => 0);
  const ts = profile.t || [0], vs = profile.values || [zeros()];
  ts.forEach((tk, k) => body.appendChild(knotRow(spec, k, tk, vs[k] || zeros())));
  table.appendChild(body); ed.appendChild(table);
  const add = document.createElement('button');
  add.type = 'button'; add.textContent = `Add ${spec.knot}`;
  add.addEventListener('click', () => {
    const rows = body.querySelectorAll('tr');
    const last = rows.length ? Number(rows[rows.length - 1].querySelector('input').value) : -1;
    body.appendChild(knotRow(spec, rows.length, last + 1, new Array(n).fill(0)));
    renumberKnots(spec);
  });
  ed.appendChild(add);
  ed.insertAdjacentHTML('beforeend', `<span class="field-error" data-for="${spec.prefix}.knots"></span>` +
    `<p class="hint">${profile.type === 'piecewise_constant' ? 'Row k holds from its time to the next row\'s.' :
      'Linear between rows.'} Before the first row its value holds, after the last row the last.</p>`);
}

// Draws the editor of `spec` (one of PROFILES) for `profile`, an API profile.
export function renderProfile(spec, profile) {
  const ed = $(spec.editor);
  ed.innerHTML = '';
  ed.classList.add('profile-editor');
  ed.dataset.field = spec.prefix;
  $(spec.select).value = profile.type;
  if (profile.type === 'constant') {
    const g = document.createElement('div'); g.className = 'grid2';
    (profile.values || spec.columns.map(() => 0)).forEach((v, i) =>
      g.appendChild(numberInput(`${spec.prefix}.values[${i}]`, v, spec.columns[i].label, spec.columns[i].unit)));
    ed.appendChild(g);
  } else if (profile.type === 'sine') {
    renderSineTable(ed, spec, profile);
  } else {
    renderKnotTable(ed, spec, profile);
  }
}

function knotRow(spec, k, t, values) {
  const tr = document.createElement('tr');
  [t, ...values].forEach((v) => {
    const td = document.createElement('td');
    const input = document.createElement('input');
    numericInput(input); input.value = v;
    td.appendChild(input); tr.appendChild(td);
  });
  const td = document.createElement('td');
  const del = document.createElement('button');
  del.type = 'button'; del.textContent = '×';
  del.addEventListener('click', () => { tr.remove(); renumberKnots(spec); });
  td.appendChild(del); tr.appendChild(td);
  setKnotFields(spec, tr, k);
  return tr;
}

function setKnotFields(spec, tr, k) {
  const inputs = tr.querySelectorAll('input');
  inputs[0].dataset.field = `${spec.prefix}.t[${k}]`;
  inputs[0].setAttribute('aria-label', `time of ${spec.knot} ${k + 1}`);
  spec.columns.forEach((col, i) => {
    inputs[i + 1].dataset.field = `${spec.prefix}.values[${k}][${i}]`;
    inputs[i + 1].setAttribute('aria-label', `${col.label} at ${spec.knot} ${k + 1}`);
  });
  tr.querySelector('button').setAttribute('aria-label', `remove ${spec.knot} ${k + 1}`);
}

function renumberKnots(spec) {
  document.querySelectorAll(`#${spec.rows} tr`).forEach((tr, k) => setKnotFields(spec, tr, k));
}

// The profile in the editor of `spec`, as the API takes it (NaN where a box
// has a problem: see num).
export function readProfile(spec) {
  const type = $(spec.select).value;
  const n = spec.columns.length, idx = [...Array(n).keys()];
  const out = { type };
  if (type === 'constant') {
    out.values = idx.map((i) => num(fieldEl(`${spec.prefix}.values[${i}]`)));
  } else if (type === 'sine') {
    for (const p of ['offset', 'amplitude', 'frequency', 'phase'])
      out[p] = idx.map((i) => num(fieldEl(`${spec.prefix}.${p}[${i}]`)));
  } else {
    out.t = []; out.values = [];
    document.querySelectorAll(`#${spec.rows} tr`).forEach((tr) => {
      const v = [...tr.querySelectorAll('input')].map(num);
      out.t.push(v[0]); out.values.push(v.slice(1));
    });
  }
  return out;
}

// A fresh profile of `type` for `spec`, from its example values.
export function defaultProfile(spec, type) {
  const ex = spec.example, fill = (v) => spec.columns.map(() => v);
  if (type === 'constant') return { type, values: ex.constant.slice() };
  if (type === 'sine') return { type, offset: fill(0), amplitude: fill(ex.amplitude), frequency: fill(0.5), phase: fill(0) };
  return { type, t: [0, 1], values: ex.knots.map((v) => v.slice()) };
}

// Gives the type choice of `spec` its options (the types it allows), and
// re-renders its editor whenever the type is changed.
export function watchProfileType(spec) {
  $(spec.select).replaceChildren(...(spec.types || PROFILE_TYPES).map((t) => new Option(t.replace('_', ' '), t)));
  $(spec.select).addEventListener('change', (e) => renderProfile(spec, defaultProfile(spec, e.target.value)));
}
