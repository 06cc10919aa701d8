// mecanum-sim explorer.
//
// The page keeps one scenario (a compare request, exactly the API's body),
// edits it through the form, encodes it in the URL hash, runs it against
// this server, and shows the runs as Plotly plots and an animated top view.
// Everything it loads comes from this server (no CDN).
'use strict';

const MODELS = ['exact', 'approximate', 'approximate_nonholonomic'];
const COLOR = { exact: '#1b5e20', approximate: '#c62828', approximate_nonholonomic: '#1565c0' };
const LABEL = { exact: 'exact', approximate: 'approximate', approximate_nonholonomic: 'approx. non-holonomic' };
const MODEL_DASH = { exact: 'solid', approximate: 'solid', approximate_nonholonomic: 'dash' };
const WHEEL_DASH = ['solid', 'dash', 'dot', 'dashdot'];
const ROBOT = [
  ['m0', 'kg', 3.1, 'body mass'], ['m1', 'kg', 0.35, 'wheel mass'], ['R', 'm', 0.05, 'wheel radius'],
  ['rho', 'm', 0.15, 'C to axle'], ['l', 'm', 0.15, 'half track'], ['J0', 'kg m²', 0.032, 'body inertia'],
  ['J1', 'kg m²', 6.25e-4, 'wheel, axle'], ['J2', 'kg m²', 3.13e-4, 'wheel, vertical'],
];
const INITIAL = [['x', 'm'], ['y', 'm'], ['psi', 'rad'], ['v_xi', 'm/s'], ['v_eta', 'm/s'], ['omega', 'rad/s']];
const TIME = [['t_end', 's', 4, 't_end'], ['samples', '', 1001, 'samples'],
  ['rtol', '', 1e-8, 'solver.rtol'], ['atol', '', 1e-10, 'solver.atol']];

const $ = (id) => document.getElementById(id);
const app = { presets: [], response: null, request: null, index: 0, playing: false, presetId: null };
window.mecanumApp = app; // for the browser tests and the curious

// ---------- form building ----------

function numberInput(field, value, label, unit, id) {
  const wrap = document.createElement('label');
  wrap.innerHTML = `<span>${label}${unit ? ` (${unit})` : ''}</span> `;
  const input = document.createElement('input');
  input.type = 'number'; input.step = 'any'; input.value = value;
  input.dataset.field = field;
  if (id) input.id = id;
  wrap.appendChild(input);
  const err = document.createElement('span');
  err.className = 'field-error'; err.setAttribute('aria-live', 'polite');
  wrap.appendChild(err);
  return wrap;
}

function buildStaticFields() {
  for (const [k, unit, def, help] of ROBOT)
    $('robot-fields').appendChild(numberInput(`robot.${k}`, def, `${k} – ${help}`, unit, `robot-${k}`));
  for (const [k, unit] of INITIAL)
    $('initial-fields').appendChild(numberInput(`initial.${k}`, 0, k, unit, `initial-${k}`));
  for (const [k, unit, def, field] of TIME)
    $('time-fields').appendChild(numberInput(field, def, k, unit, `time-${k}`));
}

function renderTorqueEditor(torques) {
  const ed = $('torque-editor');
  ed.innerHTML = '';
  const t = torques.type;
  $('torque-type').value = t;
  if (t === 'constant') {
    const g = document.createElement('div'); g.className = 'grid2';
    (torques.values || [0, 0, 0, 0]).forEach((v, i) =>
      g.appendChild(numberInput(`torques.values[${i}]`, v, `M${i + 1}`, 'N m')));
    ed.appendChild(g);
  } else if (t === 'sine') {
    const parts = ['offset', 'amplitude', 'frequency', 'phase'];
    const units = ['N m', 'N m', 'Hz', 'rad'];
    const table = document.createElement('table'); table.className = 'knots';
    table.innerHTML = `<thead><tr><th>wheel</th>${parts.map((p, j) => `<th>${p} (${units[j]})</th>`).join('')}</tr></thead>`;
    const body = document.createElement('tbody');
    for (let i = 0; i < 4; i++) {
      const tr = document.createElement('tr');
      tr.innerHTML = `<th scope="row">M${i + 1}</th>`;
      for (const p of parts) {
        const td = document.createElement('td');
        const input = document.createElement('input');
        input.type = 'number'; input.step = 'any';
        input.value = (torques[p] || [0, 0, 0, 0])[i];
        input.dataset.field = `torques.${p}[${i}]`;
        input.setAttribute('aria-label', `${p} of M${i + 1}`);
        td.appendChild(input); tr.appendChild(td);
      }
      body.appendChild(tr);
    }
    table.appendChild(body); ed.appendChild(table);
    ed.insertAdjacentHTML('beforeend', '<span class="field-error" data-for="torques.sine"></span>' +
      '<p class="hint">M<sub>i</sub> = offset + amplitude · sin(2π · frequency · t + phase)</p>');
  } else {
    const table = document.createElement('table'); table.className = 'knots';
    table.innerHTML = '<thead><tr><th>t (s)</th><th>M1</th><th>M2</th><th>M3</th><th>M4</th><th></th></tr></thead>';
    const body = document.createElement('tbody'); body.id = 'knot-rows';
    const ts = torques.t || [0], vs = torques.values || [[0, 0, 0, 0]];
    ts.forEach((tk, k) => body.appendChild(knotRow(k, tk, vs[k] || [0, 0, 0, 0])));
    table.appendChild(body); ed.appendChild(table);
    const add = document.createElement('button');
    add.type = 'button'; add.textContent = 'Add knot';
    add.addEventListener('click', () => {
      const rows = body.querySelectorAll('tr');
      const last = rows.length ? Number(rows[rows.length - 1].querySelector('input').value) : -1;
      body.appendChild(knotRow(rows.length, last + 1, [0, 0, 0, 0]));
      renumberKnots();
    });
    ed.appendChild(add);
    ed.insertAdjacentHTML('beforeend', '<span class="field-error" data-for="torques.knots"></span>' +
      `<p class="hint">${t === 'piecewise_constant' ? 'Row k holds from its time to the next row\'s.' :
        'Linear between rows.'} Before the first row its value holds, after the last row the last.</p>`);
  }
}

function knotRow(k, t, values) {
  const tr = document.createElement('tr');
  const cells = [t, ...values];
  cells.forEach((v, j) => {
    const td = document.createElement('td');
    const input = document.createElement('input');
    input.type = 'number'; input.step = 'any'; input.value = v;
    td.appendChild(input); tr.appendChild(td);
  });
  const td = document.createElement('td');
  const del = document.createElement('button');
  del.type = 'button'; del.textContent = '×';
  del.addEventListener('click', () => { tr.remove(); renumberKnots(); });
  td.appendChild(del); tr.appendChild(td);
  setKnotFields(tr, k);
  return tr;
}

function setKnotFields(tr, k) {
  const inputs = tr.querySelectorAll('input');
  inputs[0].dataset.field = `torques.t[${k}]`;
  inputs[0].setAttribute('aria-label', `time of knot ${k + 1}`);
  for (let i = 1; i < 5; i++) {
    inputs[i].dataset.field = `torques.values[${k}][${i - 1}]`;
    inputs[i].setAttribute('aria-label', `M${i} at knot ${k + 1}`);
  }
  tr.querySelector('button').setAttribute('aria-label', `remove knot ${k + 1}`);
}

function renumberKnots() {
  document.querySelectorAll('#knot-rows tr').forEach((tr, k) => setKnotFields(tr, k));
}

// ---------- form <-> request ----------

const num = (el) => (el.value.trim() === '' ? NaN : Number(el.value));
const fieldEl = (f) => document.querySelector(`[data-field="${CSS.escape(f)}"]`);

function readRequest() {
  const models = [...document.querySelectorAll('input[name=model]:checked')].map((c) => c.value);
  const req = { models };
  req.robot = {};
  for (const [k] of ROBOT) req.robot[k] = num(fieldEl(`robot.${k}`));
  req.initial = {};
  for (const [k] of INITIAL) req.initial[k] = num(fieldEl(`initial.${k}`));
  req.t_end = num(fieldEl('t_end'));
  req.samples = num(fieldEl('samples'));
  req.solver = { rtol: num(fieldEl('solver.rtol')), atol: num(fieldEl('solver.atol')), method: $('solver-method').value };
  const type = $('torque-type').value;
  const tq = { type };
  if (type === 'constant') {
    tq.values = [0, 1, 2, 3].map((i) => num(fieldEl(`torques.values[${i}]`)));
  } else if (type === 'sine') {
    for (const p of ['offset', 'amplitude', 'frequency', 'phase'])
      tq[p] = [0, 1, 2, 3].map((i) => num(fieldEl(`torques.${p}[${i}]`)));
  } else {
    tq.t = []; tq.values = [];
    document.querySelectorAll('#knot-rows tr').forEach((tr) => {
      const v = [...tr.querySelectorAll('input')].map(num);
      tq.t.push(v[0]); tq.values.push(v.slice(1));
    });
  }
  req.torques = tq;
  return req;
}

function fillForm(req) {
  const models = req.models || [req.model || 'exact'];
  document.querySelectorAll('input[name=model]').forEach((c) => { c.checked = models.includes(c.value); });
  for (const [k, , def] of ROBOT) fieldEl(`robot.${k}`).value = (req.robot && req.robot[k] !== undefined) ? req.robot[k] : def;
  for (const [k] of INITIAL) fieldEl(`initial.${k}`).value = (req.initial && req.initial[k]) || 0;
  fieldEl('t_end').value = req.t_end;
  fieldEl('samples').value = req.samples || 501;
  const s = req.solver || {};
  fieldEl('solver.rtol').value = s.rtol || 1e-8;
  fieldEl('solver.atol').value = s.atol || 1e-10;
  $('solver-method').value = s.method || 'adams';
  renderTorqueEditor(req.torques);
}

// Only what differs from the defaults goes to the server and into the URL.
function compactRequest(req) {
  const out = { models: req.models, torques: req.torques, t_end: req.t_end, samples: req.samples };
  const robot = {};
  for (const [k, , def] of ROBOT) if (req.robot[k] !== def) robot[k] = req.robot[k];
  if (Object.keys(robot).length) out.robot = robot;
  const initial = {};
  for (const [k] of INITIAL) if (req.initial[k] !== 0) initial[k] = req.initial[k];
  if (Object.keys(initial).length) out.initial = initial;
  const solver = {};
  if (req.solver.rtol !== 1e-8) solver.rtol = req.solver.rtol;
  if (req.solver.atol !== 1e-10) solver.atol = req.solver.atol;
  if (req.solver.method !== 'adams') solver.method = req.solver.method;
  if (Object.keys(solver).length) out.solver = solver;
  return out;
}

// NaN cannot travel in JSON: send it as a string so the server names the field.
const toJSON = (req) => JSON.stringify(req, (k, v) => (typeof v === 'number' && !Number.isFinite(v) ? String(v) : v));

function encodeScenario(req) {
  const bytes = new TextEncoder().encode(toJSON(req));
  let bin = '';
  bytes.forEach((b) => { bin += String.fromCharCode(b); });
  return btoa(bin).replace(/\+/g, '-').replace(/\//g, '_').replace(/=+$/, '');
}

function decodeScenario(s) {
  const bin = atob(s.replace(/-/g, '+').replace(/_/g, '/'));
  return JSON.parse(new TextDecoder().decode(Uint8Array.from(bin, (c) => c.charCodeAt(0))));
}

// ---------- status and field errors ----------

function setStatus(text, kind) {
  $('status').textContent = text;
  $('status').className = kind || '';
}

function clearFieldErrors() {
  document.querySelectorAll('.field-error').forEach((e) => { e.textContent = ''; });
  document.querySelectorAll('[aria-invalid]').forEach((e) => e.removeAttribute('aria-invalid'));
}

// The element for an API field path, walking up "torques.values[1][3]" ->
// "torques.values[1]" -> "torques.values" -> "torques" until one exists.
function findFieldTarget(field) {
  for (let f = field; ;) {
    const el = fieldEl(f);
    if (el) return el;
    const up = f.replace(/(\[\d+\]|\.[^.[\]]+)$/, '');
    if (up === f) break;
    f = up;
  }
  if (field.startsWith('torques')) return $('torque-editor');
  if (field.startsWith('model')) return $('models');
  return null;
}

// Puts the server's message next to the field it names; returns the element
// marked, or null when the page has no such field.
function showFieldError(field, message) {
  const target = findFieldTarget(field);
  if (!target) return null;
  const details = target.closest('details');
  if (details) details.open = true;
  target.setAttribute('aria-invalid', 'true');
  let err = target.querySelector('.field-error');
  if (target.tagName === 'INPUT' || target.tagName === 'SELECT') {
    err = target.parentElement.querySelector('.field-error');
    const label = target.closest('label');
    if (!err && label && label.nextElementSibling && label.nextElementSibling.classList.contains('field-error'))
      err = label.nextElementSibling;
    if (!err) err = target.closest('#torque-editor, fieldset').querySelector('.field-error');
  }
  if (err) err.textContent = message;
  if (target.focus) target.focus();
  return target;
}

// ---------- talking to the server ----------

async function post(path, body, accept) {
  for (let attempt = 1; ; attempt++) {
    const resp = await fetch(path, {
      method: 'POST', body, headers: { 'Content-Type': 'application/json', Accept: accept || 'application/json' },
    });
    if (resp.status !== 503 || attempt >= 6) return resp;
    const wait = Math.min(Number(resp.headers.get('Retry-After')) || 1, 10) * attempt;
    setStatus(`The server is busy (all workers occupied); retrying in ${wait} s (attempt ${attempt} of 5)…`, 'busy');
    await new Promise((r) => setTimeout(r, wait * 1000));
  }
}

function endpointFor(req) {
  if (req.models.length >= 2) return ['/api/v1/compare', req];
  const { models, ...rest } = req;
  return ['/api/v1/simulate', { model: models[0], ...rest }];
}

async function runScenario() {
  clearFieldErrors();
  const full = readRequest();
  if (full.models.length === 0) {
    showFieldError('models', 'Choose at least one model.');
    setStatus('Choose at least one model.', 'error');
    return;
  }
  const req = compactRequest(full);
  app.request = req;
  history.replaceState(null, '', `#scenario=${encodeScenario(req)}`);
  setStatus('Running…');
  $('run').disabled = true;
  try {
    const [path, body] = endpointFor(req);
    const resp = await post(path, toJSON(body));
    const data = await resp.json();
    if (!resp.ok) {
      const e = data.error || { message: `HTTP ${resp.status}` };
      const where = e.field ? showFieldError(e.field, e.message) : null;
      setStatus(`${resp.status === 503 ? 'Server busy' : 'The server refused the scenario'}: ${e.message}` +
        (e.field && !where ? ` (field ${e.field})` : ''), 'error');
      return;
    }
    const result = data.runs ? data : { reference: data.model, runs: { [data.model]: data }, divergence: {} };
    app.response = result;
    showResults(result);
    const n = Object.keys(result.runs).length;
    const first = Object.values(result.runs)[0];
    setStatus(`Done: ${n} model${n > 1 ? 's' : ''}, ${first.series.t.length} samples over ${req.t_end} s.`);
  } catch (err) {
    setStatus(`Could not reach the server: ${err.message}`, 'error');
  } finally {
    $('run').disabled = false;
  }
}

// ---------- plots ----------

const baseLayout = (title, xt, yt) => ({
  title: { text: title, font: { size: 15 } }, margin: { l: 60, r: 60, t: 40, b: 50 },
  xaxis: { title: { text: xt } }, yaxis: { title: { text: yt } }, legend: { orientation: 'h', y: -0.3, yanchor: 'top' },
  hovermode: 'closest', font: { size: 13 }, dragmode: 'zoom',
});
const plotConfig = { responsive: true, displaylogo: false, scrollZoom: true,
  toImageButtonOptions: { format: 'png', filename: 'mecanum-plot', scale: 2 } };

function line(name, model, x, y, extra) {
  return Object.assign({ type: 'scatter', mode: 'lines', name, x, y, legendgroup: model,
    line: { color: COLOR[model], dash: MODEL_DASH[model], width: 2 } }, extra || {});
}

const TIME_PLOTS = ['plot-xy', 'plot-psi', 'plot-wheels', 'plot-divergence', 'plot-energy', 'plot-residual', 'plot-forces'];

function showResults(result) {
  const runs = result.runs, names = MODELS.filter((m) => runs[m]);
  const ref = result.reference;
  const tr = {};
  tr.path = names.map((m) => line(LABEL[m], m, runs[m].series.x, runs[m].series.y));
  tr.xy = names.flatMap((m) => [
    line(`${LABEL[m]} x`, m, runs[m].series.t, runs[m].series.x),
    line(`${LABEL[m]} y`, m, runs[m].series.t, runs[m].series.y, { line: { color: COLOR[m], dash: 'dot', width: 2 } })]);
  tr.psi = names.map((m) => line(LABEL[m], m, runs[m].series.t, runs[m].series.psi));
  tr.wheels = names.flatMap((m) => [1, 2, 3, 4].map((i) => line(`${LABEL[m]} w${i}`, m, runs[m].series.t,
    runs[m].series[`w${i}`], { line: { color: COLOR[m], dash: WHEEL_DASH[i - 1], width: 1.6 } })));
  tr.divergence = Object.entries(result.divergence).flatMap(([m, d]) => [
    line(`${LABEL[m]} |Δr|`, m, runs[m].series.t, d.position),
    line(`${LABEL[m]} Δψ`, m, runs[m].series.t, d.heading, { yaxis: 'y2', line: { color: COLOR[m], dash: 'dot', width: 2 } })]);
  tr.energy = names.flatMap((m) => [
    line(`${LABEL[m]} T − T(0)`, m, runs[m].series.t, runs[m].series.kinetic_energy.map((v) => v - runs[m].series.kinetic_energy[0])),
    line(`${LABEL[m]} work`, m, runs[m].series.t, runs[m].series.work, { line: { color: COLOR[m], dash: 'dot', width: 3 } })]);
  tr.residual = names.map((m) => line(LABEL[m], m, runs[m].series.t, runs[m].series.constraint_residual));
  tr.forces = runs.exact ? [1, 2, 3, 4].map((i) => line(`F${i}`, 'exact', runs.exact.series.t, runs.exact.series[`F${i}`],
    { line: { color: ['#1b5e20', '#558b2f', '#00897b', '#827717'][i - 1], dash: WHEEL_DASH[i - 1], width: 1.6 } })) : [];

  const pathLayout = baseLayout('Trajectory of the centre of mass y(x)', 'x (m)', 'y (m)');
  pathLayout.yaxis.scaleanchor = 'x'; pathLayout.yaxis.scaleratio = 1;
  const div = baseLayout(`Divergence from ${LABEL[ref]}`, 't (s)', '|r − r_ref| (m)');
  div.yaxis2 = { title: { text: 'ψ − ψ_ref (rad)' }, overlaying: 'y', side: 'right' };
  if (!tr.divergence.length) div.annotations = [{ text: 'Choose two or more models to compare', showarrow: false, xref: 'paper', yref: 'paper', x: 0.5, y: 0.5 }];
  const forces = baseLayout('Constraint forces along the roller axes (exact model)', 't (s)', 'F (N)');
  if (!tr.forces.length) forces.annotations = [{ text: 'Only the exact model has them', showarrow: false, xref: 'paper', yref: 'paper', x: 0.5, y: 0.5 }];

  Plotly.react('plot-path', tr.path, pathLayout, plotConfig);
  Plotly.react('plot-xy', tr.xy, baseLayout('Position x(t) (solid), y(t) (dotted)', 't (s)', 'm'), plotConfig);
  Plotly.react('plot-psi', tr.psi, baseLayout('Heading ψ(t) — the same in every model (45)', 't (s)', 'rad'), plotConfig);
  Plotly.react('plot-wheels', tr.wheels, baseLayout('Wheel speeds w1…w4', 't (s)', 'rad/s'), plotConfig);
  Plotly.react('plot-divergence', tr.divergence, div, plotConfig);
  Plotly.react('plot-energy', tr.energy, baseLayout('Energy balance: T − T(0) (solid) against the torques\' work (dotted)', 't (s)', 'J'), plotConfig);
  Plotly.react('plot-residual', tr.residual, baseLayout('Constraint residual w1+w2−w3−w4 (wheel slip)', 't (s)', 'rad/s'), plotConfig);
  Plotly.react('plot-forces', tr.forces, forces, plotConfig);

  const rows = Object.entries(result.divergence).map(([m, d]) =>
    `<li><span class="m-${m}">${LABEL[m]}</span>: ends ${d.final_position.toPrecision(3)} m from ${LABEL[ref]}` +
    ` (largest ${d.max_position.toPrecision(3)} m); largest heading difference ${d.max_heading.toPrecision(3)} rad</li>`);
  $('summary').innerHTML = rows.length ? `<ul>${rows.join('')}</ul>` : '';

  const n = runs[names[0]].series.t.length;
  $('scrubber').max = String(n - 1);
  setFrame(Math.min(app.index, n - 1), true);
}

let lastCursor = 0;
function moveCursors(t, force) {
  const now = performance.now();
  if (!force && now - lastCursor < 150) return; // relayout of 7 plots is not free
  lastCursor = now;
  const shape = { type: 'line', xref: 'x', yref: 'paper', x0: t, x1: t, y0: 0, y1: 1, line: { color: '#555', width: 1, dash: 'dot' } };
  for (const id of TIME_PLOTS) if ($(id).data) Plotly.relayout(id, { shapes: [shape] });
}

// ---------- animation ----------

function setFrame(i, forceCursor) {
  if (!app.response) return;
  app.index = i;
  $('scrubber').value = String(i);
  const first = Object.values(app.response.runs)[0];
  const t = first.series.t[i];
  $('time-label').textContent = `t = ${t.toFixed(3)} s`;
  drawRobots(i);
  moveCursors(t, forceCursor);
}

function drawRobots(i) {
  const cv = $('robot-view'), ctx = cv.getContext('2d');
  const runs = app.response.runs, names = MODELS.filter((m) => runs[m]);
  const p = runs[names[0]].robot;
  const reach = Math.hypot(p.rho + p.R, p.l + 0.3 * p.R) * 1.15;
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const m of names) {
    const s = runs[m].series;
    for (let k = 0; k < s.x.length; k++) {
      x0 = Math.min(x0, s.x[k]); x1 = Math.max(x1, s.x[k]); y0 = Math.min(y0, s.y[k]); y1 = Math.max(y1, s.y[k]);
    }
  }
  x0 -= reach; x1 += reach; y0 -= reach; y1 += reach;
  const scale = Math.min(cv.width / (x1 - x0), cv.height / (y1 - y0)); // equal axes
  const ox = (cv.width - scale * (x1 - x0)) / 2, oy = (cv.height - scale * (y1 - y0)) / 2;
  const X = (x) => ox + (x - x0) * scale, Y = (y) => cv.height - oy - (y - y0) * scale;
  ctx.fillStyle = '#fff'; ctx.fillRect(0, 0, cv.width, cv.height);
  drawGrid(ctx, cv, X, Y, x0, x1, y0, y1);
  for (const m of names) { // trails
    const s = runs[m].series;
    ctx.strokeStyle = COLOR[m]; ctx.globalAlpha = 0.85; ctx.lineWidth = 2;
    ctx.setLineDash(MODEL_DASH[m] === 'dash' ? [7, 6] : []);
    ctx.beginPath();
    for (let k = 0; k <= i; k++) (k ? ctx.lineTo(X(s.x[k]), Y(s.y[k])) : ctx.moveTo(X(s.x[k]), Y(s.y[k])));
    ctx.stroke();
  }
  ctx.setLineDash([]); ctx.globalAlpha = 1;
  for (const m of names) {
    const s = runs[m].series;
    drawRobot(ctx, X(s.x[i]), Y(s.y[i]), s.psi[i], scale, runs[m].robot, COLOR[m], runs[m].model === 'approximate_nonholonomic');
  }
  ctx.font = '14px system-ui, sans-serif';
  names.forEach((m, k) => { ctx.fillStyle = COLOR[m]; ctx.fillText(`■ ${LABEL[m]}`, 10, 20 + 18 * k); });
}

function drawGrid(ctx, cv, X, Y, x0, x1, y0, y1) {
  const span = Math.max(x1 - x0, y1 - y0);
  const step = Math.pow(10, Math.floor(Math.log10(span / 4)));
  ctx.strokeStyle = '#eee'; ctx.lineWidth = 1; ctx.fillStyle = '#888'; ctx.font = '11px system-ui, sans-serif';
  for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) {
    ctx.beginPath(); ctx.moveTo(X(x), 0); ctx.lineTo(X(x), cv.height); ctx.stroke();
    ctx.fillText(`${+x.toFixed(6)} m`, X(x) + 2, cv.height - 4);
  }
  for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) {
    ctx.beginPath(); ctx.moveTo(0, Y(y)); ctx.lineTo(cv.width, Y(y)); ctx.stroke();
  }
}

// Body-frame positions (10): wheel 1 (rho, l), 2 (rho, -l), 3 (-rho, l), 4 (-rho, -l);
// roller axes gamma_1 = gamma_4 = (1, -1)/sqrt2, gamma_2 = gamma_3 = (1, 1)/sqrt2.
function drawRobot(ctx, cx, cy, psi, scale, p, color, dashed) {
  ctx.save();
  ctx.translate(cx, cy); ctx.rotate(-psi); ctx.scale(scale, -scale); // body axes, y up
  const lw = 1.5 / scale;
  ctx.lineWidth = lw; ctx.strokeStyle = color;
  ctx.fillStyle = color; ctx.globalAlpha = 0.12;
  ctx.fillRect(-p.rho, -p.l * 0.75, 2 * p.rho, 1.5 * p.l);
  ctx.globalAlpha = 1;
  if (dashed) ctx.setLineDash([6 / scale, 4 / scale]);
  ctx.strokeRect(-p.rho, -p.l * 0.75, 2 * p.rho, 1.5 * p.l);
  ctx.setLineDash([]);
  ctx.beginPath(); ctx.moveTo(0, 0); ctx.lineTo(p.rho * 0.9, 0); ctx.stroke(); // heading
  const wheels = [[p.rho, p.l, -1], [p.rho, -p.l, 1], [-p.rho, p.l, 1], [-p.rho, -p.l, -1]];
  const w = 0.45 * p.R;
  // the non-holonomic robot sits on the exact one: draw it see-through
  if (dashed) ctx.setLineDash([4 / scale, 3 / scale]);
  for (const [wx, wy, g] of wheels) {
    ctx.fillStyle = '#fff';
    if (!dashed) ctx.fillRect(wx - p.R, wy - w / 2, 2 * p.R, w);
    ctx.strokeRect(wx - p.R, wy - w / 2, 2 * p.R, w);
    ctx.beginPath(); // rollers along gamma: (1, g)/sqrt2
    for (let k = -2; k <= 2; k++) {
      const ax = wx + k * p.R * 0.4;
      ctx.moveTo(ax - w * 0.45, wy - g * w * 0.45); ctx.lineTo(ax + w * 0.45, wy + g * w * 0.45);
    }
    ctx.stroke();
  }
  ctx.restore();
}

let lastTick = 0;
function tick(now) {
  if (!app.playing || !app.response) return;
  const s = Object.values(app.response.runs)[0].series.t;
  const dt = Math.min((now - lastTick) / 1000, 0.1) * Number($('speed').value);
  lastTick = now;
  const tNow = s[app.index] + dt;
  let i = app.index;
  while (i < s.length - 1 && s[i + 1] <= tNow) i++;
  if (i === app.index && dt > 0 && i < s.length - 1 && s[i + 1] - s[i] <= dt) i++;
  setFrame(i, false);
  if (i >= s.length - 1) { setPlaying(false); return; }
  requestAnimationFrame(tick);
}

function setPlaying(on) {
  app.playing = on;
  $('play').textContent = on ? 'Pause' : 'Play';
  $('play').setAttribute('aria-pressed', String(on));
  if (on) {
    const n = Number($('scrubber').max);
    if (app.index >= n) setFrame(0, true);
    lastTick = performance.now();
    requestAnimationFrame(tick);
  } else if (app.response) {
    moveCursors(Object.values(app.response.runs)[0].series.t[app.index], true);
  }
}

// ---------- downloads and sharing ----------

function download(name, blob) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(blob); a.download = name;
  document.body.appendChild(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

async function downloadCsv() {
  if (!app.request) { setStatus('Run a scenario first.', 'error'); return; }
  const [path, body] = endpointFor(app.request);
  const resp = await post(`${path}?format=csv`, toJSON(body), 'text/csv');
  if (!resp.ok) { setStatus(`CSV export failed: HTTP ${resp.status}`, 'error'); return; }
  download(`mecanum-${app.presetId || 'scenario'}.csv`, await resp.blob());
}

function downloadJson() {
  if (!app.response) { setStatus('Run a scenario first.', 'error'); return; }
  download(`mecanum-${app.presetId || 'scenario'}.json`,
    new Blob([JSON.stringify({ request: app.request, response: app.response })], { type: 'application/json' }));
}

async function copyLink() {
  const req = compactRequest(readRequest());
  history.replaceState(null, '', `#scenario=${encodeScenario(req)}`);
  try {
    await navigator.clipboard.writeText(location.href);
    setStatus('Link copied: it reproduces this scenario.');
  } catch {
    setStatus(`Copy this link: ${location.href}`);
  }
}

// ---------- start ----------

function selectPreset(p, button) {
  app.presetId = p.id;
  document.querySelectorAll('#presets button').forEach((b) => b.setAttribute('aria-pressed', String(b === button)));
  $('preset-description').textContent = p.description;
  fillForm(p.request);
  app.index = 0;
  return runScenario();
}

async function init() {
  buildStaticFields();
  renderTorqueEditor({ type: 'constant', values: [0.05, 0.25, -0.05, 0.2] });
  $('torque-type').addEventListener('change', (e) => {
    const t = e.target.value;
    const m = t === 'constant' ? { type: t, values: [0, 0, 0, 0] }
      : t === 'sine' ? { type: t, offset: [0, 0, 0, 0], amplitude: [0.1, 0.1, 0.1, 0.1], frequency: [0.5, 0.5, 0.5, 0.5], phase: [0, 0, 0, 0] }
        : { type: t, t: [0, 1], values: [[0.05, 0.05, 0.05, 0.05], [0.05, 0.25, -0.05, 0.2]] };
    renderTorqueEditor(m);
  });
  $('scenario').addEventListener('submit', (e) => { e.preventDefault(); app.presetId = null; runScenario(); });
  $('play').addEventListener('click', () => setPlaying(!app.playing));
  $('scrubber').addEventListener('input', (e) => { setPlaying(false); setFrame(Number(e.target.value), true); });
  $('download-csv').addEventListener('click', () => downloadCsv().catch((e) => setStatus(String(e), 'error')));
  $('download-json').addEventListener('click', downloadJson);
  $('copy-link').addEventListener('click', copyLink);

  try {
    const resp = await fetch('/api/v1/presets');
    app.presets = (await resp.json()).presets;
  } catch (e) {
    setStatus(`Cannot load the presets: ${e.message}`, 'error');
  }
  for (const p of app.presets) {
    const b = document.createElement('button');
    b.type = 'button'; b.textContent = p.title; b.dataset.preset = p.id; b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => selectPreset(p, b));
    $('presets').appendChild(b);
  }
  if (window.mecanumMapFromUrl && await window.mecanumMapFromUrl()) return; // a shared map (map.js)
  const m = /#scenario=([A-Za-z0-9_-]+)/.exec(location.hash);
  if (m) {
    try {
      fillForm(decodeScenario(m[1]));
      await runScenario();
      return;
    } catch (e) {
      setStatus(`The link's scenario could not be read: ${e.message}`, 'error');
    }
  }
  if (app.presets.length) await selectPreset(app.presets[0], $('presets').firstChild);
}

init();
