// mecanum-sim explorer: the divergence map view.
//
// The scenario on the left is the base of a sweep (POST /api/v1/sweep) over
// one or two of its numbers.  The page splits the grid into sub-sweeps of a
// few rows, each small enough for a synchronous answer, and sends several at
// once: behind the load balancer of the compose stack they spread over the
// replicas, and the servers keep no state for them.  Progress is the share
// of rows answered.  The paper's coincidence conditions are drawn over the
// map; clicking a cell opens that scenario in the comparison view.
//
// Uses app.js's globals ($, readRequest, compactRequest, fillForm,
// runScenario, toJSON, showFieldError, clearFieldErrors, app).
'use strict';

const MAP_DEFAULT_SYNC = 256; // if /api/v1/limits cannot be read
const MAP_SAMPLES = 201;      // samples per run: the metrics need the end and the largest gap

// Sweepable numbers: JSON Pointers into the request, with a label.
function mapParameters(torqueType) {
  const wheel = (p, label, unit) => [0, 1, 2, 3].map((i) => [`/torques/${p}/${i}`, `${label}${i + 1} (${unit})`]);
  const torques = torqueType === 'constant' ? wheel('values', 'M', 'N m')
    : torqueType === 'sine' ? [...wheel('offset', 'offset M', 'N m'), ...wheel('amplitude', 'amplitude M', 'N m'),
      ...wheel('frequency', 'frequency M', 'Hz')]
      : [];
  return [...torques,
    ['/initial/omega', 'initial ω (rad/s)'], ['/initial/v_xi', 'initial v_ξ (m/s)'], ['/initial/v_eta', 'initial v_η (m/s)'],
    ['/robot/m0', 'body mass m0 (kg)'], ['/robot/J0', 'body inertia J0 (kg m²)'], ['/robot/rho', 'half-width ρ (m)'],
    ['/robot/l', 'half-length l (m)'], ['/t_end', 't_end (s)']];
}

const mapState = { limits: null, running: null, result: null, lines: [], requests: 0 };
app.map = mapState; // for the browser tests

function showView(name) {
  const map = name === 'map';
  $('results').hidden = map;
  $('map-view').hidden = !map;
  $('tab-compare').setAttribute('aria-selected', String(!map));
  $('tab-map').setAttribute('aria-selected', String(map));
  if (map) {
    refreshParameterLists();
    if (mapState.result) Plotly.Plots.resize('plot-map');
  }
}

function refreshParameterLists() {
  const params = mapParameters($('torque-type').value);
  [0, 1].forEach((a) => {
    const sel = $(`map-path-${a}`);
    const keep = sel.value;
    sel.textContent = '';
    for (const [path, label] of params) {
      const o = document.createElement('option');
      o.value = path; o.textContent = label;
      sel.appendChild(o);
    }
    const fallback = params[Math.min(a + 1, params.length - 1)][0];
    sel.value = params.some(([p]) => p === keep) ? keep : fallback;
  });
}

const labelOf = (path) => (mapParameters($('torque-type').value).find(([p]) => p === path) || [path, path])[1];

// RFC 6901 pointer set on a plain object, creating missing objects.
function setPointer(obj, path, value) {
  const keys = path.slice(1).split('/').map((k) => k.replace(/~1/g, '/').replace(/~0/g, '~'));
  let cur = obj;
  for (let i = 0; i < keys.length - 1; i++) {
    if (cur[keys[i]] === undefined || cur[keys[i]] === null) cur[keys[i]] = {};
    cur = cur[keys[i]];
  }
  cur[keys[keys.length - 1]] = value;
}

function readMapForm() {
  const axis = (a) => ({
    path: $(`map-path-${a}`).value, from: Number($(`map-from-${a}`).value),
    to: Number($(`map-to-${a}`).value), steps: Number($(`map-steps-${a}`).value),
  });
  const params = [axis(0)];
  if ($('map-use-1').checked) params.push(axis(1));
  return {
    params, metric: $('map-metric').value, model: $('map-model').value,
    parallel: Math.max(1, Math.min(16, Math.round(Number($('map-parallel').value) || 4))),
  };
}

function mapStatus(text, kind) {
  $('map-status').textContent = text;
  $('map-status').className = kind || '';
}

function setProgress(done, total) {
  $('map-progress').value = total ? done / total : 0;
  $('map-progress-label').textContent = total ? `${Math.round((100 * done) / total)} %` : '';
}

async function fetchLimits() {
  if (mapState.limits) return mapState.limits;
  try {
    const r = await fetch('/api/v1/limits');
    if (r.ok) mapState.limits = await r.json();
  } catch { /* fall back */ }
  return mapState.limits || { sweep_sync_points: MAP_DEFAULT_SYNC, max_sweep_points: 10000 };
}

// One sub-sweep, retried politely while the server is busy (503).
async function postSweep(body, signal) {
  for (let attempt = 1; ; attempt++) {
    mapState.requests++;
    const resp = await fetch('/api/v1/sweep', {
      method: 'POST', body, signal, headers: { 'Content-Type': 'application/json', Accept: 'application/json' },
    });
    if (resp.status !== 503 || attempt >= 8) return resp;
    const wait = Math.min(Number(resp.headers.get('Retry-After')) || 1, 10);
    mapStatus(`The server is busy; retrying a part of the map in ${wait} s…`, 'busy');
    await new Promise((r, j) => {
      const t = setTimeout(r, wait * 1000);
      signal.addEventListener('abort', () => { clearTimeout(t); j(new DOMException('aborted', 'AbortError')); });
    });
  }
}

// The first axis as the server would compute it (sweep_decode's formula,
// rounded to 15 significant digits: -0.06, not -0.060000000000000005).
function axisValues(p) {
  const v = [];
  for (let k = 0; k < p.steps; k++)
    v.push(k + 1 === p.steps ? p.to : Number((p.from + ((p.to - p.from) * k) / (p.steps - 1)).toPrecision(15)));
  return v;
}

async function runMap() {
  clearFieldErrors();
  $('map-param-0').removeAttribute('aria-invalid');
  $('map-param-1').removeAttribute('aria-invalid');
  const form = readMapForm();
  for (const [a, p] of form.params.entries()) {
    if (!Number.isFinite(p.from) || !Number.isFinite(p.to) || !Number.isInteger(p.steps) || p.steps < 2 || p.steps > 1000) {
      showFieldError(`parameters[${a}]`, 'from and to must be numbers and steps a whole number from 2 to 1000.');
      mapStatus('Check the parameter ranges.', 'error');
      return;
    }
  }
  if (form.params.length === 2 && form.params[0].path === form.params[1].path) {
    showFieldError('parameters[1]', 'Choose two different parameters.');
    mapStatus('Choose two different parameters.', 'error');
    return;
  }
  const limits = await fetchLimits();
  const n0 = form.params[0].steps, n1 = form.params.length > 1 ? form.params[1].steps : 1;
  const sync = limits.sweep_sync_points || MAP_DEFAULT_SYNC;
  if (n1 > sync) {
    showFieldError('parameters[1]', `At most ${sync} steps on the second axis (one synchronous request per row).`);
    mapStatus('The second axis is too fine.', 'error');
    return;
  }
  if (n0 * n1 > (limits.max_sweep_points || 10000) * 4) {
    mapStatus(`${n0 * n1} points is more than this page sends (${4 * limits.max_sweep_points}).`, 'error');
    return;
  }
  const full = readRequest();
  const base = compactRequest(full);
  base.models = ['exact', form.model];
  base.samples = Math.min(MAP_SAMPLES, Number(base.samples) || MAP_SAMPLES);
  const xs = axisValues(form.params[0]);
  // rows per request: what a synchronous sweep allows, and small enough that
  // every parallel slot gets a few requests (progress, and spread over replicas)
  const rows = Math.max(1, Math.min(Math.floor(sync / n1), Math.ceil(n0 / (3 * form.parallel))));
  const chunks = [];
  for (let r = 0; r < n0; r += rows) chunks.push(xs.slice(r, r + rows));

  if (mapState.running) mapState.running.abort();
  const ctl = new AbortController();
  mapState.running = ctl;
  mapState.requests = 0;
  const grid = new Array(n0);
  let axis1 = null, done = 0, next = 0, failure = null;
  const t0 = performance.now();
  $('map-run').disabled = true;
  $('map-cancel').disabled = false;
  setProgress(0, chunks.length);
  mapStatus(`Running ${n0 * n1} points in ${chunks.length} requests, ${Math.min(form.parallel, chunks.length)} at a time…`);

  async function lane() {
    while (!failure && !ctl.signal.aborted && next < chunks.length) {
      const c = next++;
      const params = [{ path: form.params[0].path, values: chunks[c] }];
      if (form.params.length > 1) params.push(form.params[1]);
      const resp = await postSweep(toJSON({ base, parameters: params, metric: form.metric }), ctl.signal);
      const data = await resp.json();
      if (!resp.ok) {
        failure = data.error || { message: `HTTP ${resp.status}` };
        ctl.abort();
        return;
      }
      const g = data.grid[form.model];
      for (let i = 0; i < chunks[c].length; i++) grid[c * rows + i] = g[i].map((v) => v);
      if (data.axes.length > 1) axis1 = data.axes[1];
      done++;
      setProgress(done, chunks.length);
    }
  }
  try {
    await Promise.all(Array.from({ length: Math.min(form.parallel, chunks.length) }, lane));
  } catch (e) {
    if (e.name !== 'AbortError') failure = { message: `Could not reach the server: ${e.message}` };
  } finally {
    $('map-run').disabled = false;
    $('map-cancel').disabled = true;
    if (mapState.running === ctl) mapState.running = null;
  }
  if (failure) {
    const field = failure.field || '';
    if (field && !field.startsWith('parameters')) showFieldError(field, failure.message);
    else if (field) showFieldError(field, failure.message);
    mapStatus(`The server refused the map: ${failure.message}`, 'error');
    return;
  }
  if (ctl.signal.aborted) {
    mapStatus(`Cancelled after ${done} of ${chunks.length} requests.`);
    return;
  }
  history.replaceState(null, '', `#map=${encodeScenario({ base, parameters: form.params, metric: form.metric, model: form.model })}`);
  const seconds = (performance.now() - t0) / 1000;
  mapState.result = { base, form, axes: form.params.length > 1 ? [xs, axis1] : [xs], grid, seconds };
  drawMap(mapState.result);
  $('map-csv').disabled = false;
  $('map-link').disabled = false;
  mapStatus(`Done: ${n0 * n1} points in ${seconds.toFixed(1)} s (${chunks.length} requests).`);
}

// ---- the paper's coincidence conditions, as lines in the swept plane ----

// Each condition: linear equations c . (M1..M4) = 0 on constant torques.
function coincidenceSets(metric, model) {
  if (metric === 'final_wheel_speed')
    return [
      { name: '(73) M4 = M1, M3 = M2: translation, same wheels', eqs: [[1, 0, 0, -1], [0, 1, -1, 0]] },
      { name: '(75) M4 = −M3 = M2 = −M1: rotation', eqs: [[1, 1, 0, 0], [0, 1, 1, 0], [0, 0, 1, 1]] },
    ];
  if (model !== 'approximate') return [];
  return [
    { name: '(79) M1 + M3 = M2 + M4: translation', eqs: [[1, -1, 1, -1]] },
    { name: '(88) M2 + M3 = 0, M1 + M4 = 0: rotation', eqs: [[0, 1, 1, 0], [1, 0, 0, 1]] },
  ];
}

// Solves the equations over the swept torques (others at the base values):
// null (no solution in the plane), {all: true}, {line: [a, b, r]} meaning
// a x + b y + r = 0, or {point: [x, y]}.
function solvePlane(eqs, base, idx) {
  const lines = [];
  for (const c of eqs) {
    let a = 0, b = 0, r = 0;
    for (let k = 0; k < 4; k++) {
      if (k === idx[0]) a += c[k];
      else if (k === idx[1]) b += c[k];
      else r += c[k] * base[k];
    }
    if (a === 0 && b === 0) {
      if (Math.abs(r) > 1e-12) return null;
    } else {
      lines.push([a, b, r]);
    }
  }
  if (!lines.length) return { all: true };
  const [a1, b1, r1] = lines[0];
  let point = null;
  for (const [a2, b2, r2] of lines.slice(1)) {
    const det = a1 * b2 - a2 * b1;
    if (Math.abs(det) < 1e-12) {
      // parallel: the same line or none
      const scale = Math.abs(a1) > 0 ? a2 / a1 : b2 / b1;
      if (Math.abs(r2 - scale * r1) > 1e-12) return null;
      continue;
    }
    const p = [(b1 * r2 - b2 * r1) / det, (a2 * r1 - a1 * r2) / det];
    if (point && (Math.abs(point[0] - p[0]) > 1e-12 || Math.abs(point[1] - p[1]) > 1e-12)) return null;
    point = p;
  }
  return point ? { point } : { line: lines[0] };
}

// The plotted extent of an axis of cells: half a step beyond the first and last value.
function cellRange(v) {
  const lo = Math.min(...v), hi = Math.max(...v);
  const half = v.length > 1 ? (hi - lo) / (v.length - 1) / 2 : 0;
  return [lo - half, hi + half];
}

function coincidenceTraces(res) {
  const { base, form, axes } = res;
  const traces = [], notes = [];
  const idx = form.params.map((p) => {
    const m = /^\/torques\/values\/([0-3])$/.exec(p.path);
    return m ? Number(m[1]) : -1;
  });
  const atRest = !base.initial || ['v_xi', 'v_eta', 'omega'].every((k) => !base.initial[k]);
  if (form.metric === 'max_heading') {
    notes.push('The heading ψ(t) is the same in every model (45): this map is zero to solver tolerance everywhere.');
    return { traces, notes };
  }
  if (form.model === 'approximate_nonholonomic' && form.metric !== 'final_wheel_speed') {
    notes.push('The non-holonomic variant keeps the exact body path for any torques (55)–(58): expect zero to solver tolerance.');
    return { traces, notes };
  }
  if (base.torques.type !== 'constant' || !atRest) {
    notes.push('Coincidence lines are drawn for constant torques from rest, as in the paper.');
    return { traces, notes };
  }
  if (idx.some((i) => i < 0)) {
    notes.push('Coincidence lines are drawn when the swept numbers are wheel torques.');
    return { traces, notes };
  }
  const M = base.torques.values;
  const twoD = axes.length > 1;
  const [x0, x1] = cellRange(axes[0]);
  const [y0, y1] = twoD ? cellRange(axes[1]) : [0, 0];
  const dashes = ['dash', 'dot'];
  coincidenceSets(form.metric, form.model).forEach((set, si) => {
    const sol = solvePlane(set.eqs, M, twoD ? idx : [idx[0], -1]);
    const style = { color: '#111', width: 2.5, dash: dashes[si % 2] };
    if (!sol) return;
    if (sol.all) { notes.push(`The base satisfies ${set.name} for every value swept.`); return; }
    let xs = [], ys = [];
    if (!twoD) {
      // one parameter: the condition picks one value of it
      const [a, , r] = sol.line || [1, 0, -sol.point[0]];
      if (a === 0) return;
      const x = -r / a;
      if (x < x0 || x > x1) return;
      traces.push({ type: 'scatter', mode: 'lines', name: set.name, x: [x, x], y: [0, 1], yaxis: 'y2', line: style, hoverinfo: 'name' });
      return;
    }
    if (sol.point) {
      const [x, y] = sol.point;
      if (x >= x0 && x <= x1 && y >= y0 && y <= y1)
        traces.push({ type: 'scatter', mode: 'markers', name: set.name, x: [x], y: [y],
          marker: { symbol: 'circle-open', size: 16, color: '#111', line: { width: 3 } } });
      return;
    }
    const [a, b, r] = sol.line;
    if (b !== 0) { xs = [x0, x1]; ys = xs.map((x) => -(a * x + r) / b); } else { xs = [-r / a, -r / a]; ys = [y0, y1]; }
    traces.push({ type: 'scatter', mode: 'lines', name: set.name, x: xs, y: ys, line: style, hoverinfo: 'name' });
  });
  return { traces, notes };
}

const METRIC_UNIT = { final_position: 'm', max_position: 'm', max_heading: 'rad', final_wheel_speed: 'rad/s' };
const METRIC_TEXT = {
  final_position: 'distance at t_end', max_position: 'largest distance', max_heading: 'largest heading gap',
  final_wheel_speed: 'largest wheel-speed gap at t_end',
};

function drawMap(res) {
  const { form, axes, grid } = res;
  const log = $('map-log').checked;
  const unit = METRIC_UNIT[form.metric];
  const title = `${form.model} vs exact: ${METRIC_TEXT[form.metric]} (${unit})`;
  const tr = (v) => (log ? Math.log10(Math.max(v, 1e-16)) : v);
  const { traces: lines, notes } = coincidenceTraces(res);
  mapState.lines = lines.map((l) => ({ name: l.name, x: l.x, y: l.y }));
  const layout = baseLayout(title, labelOf(form.params[0].path), axes.length > 1 ? labelOf(form.params[1].path) : `${unit}${log ? ' (log)' : ''}`);
  layout.legend = { orientation: 'h', y: -0.18, yanchor: 'top' };
  let data;
  if (axes.length > 1) {
    // rows of the grid are values of the first parameter: transpose for x
    const z = axes[1].map((_, j) => grid.map((row) => tr(row[j])));
    const raw = axes[1].map((_, j) => grid.map((row) => row[j]));
    data = [{
      type: 'heatmap', x: axes[0], y: axes[1], z, customdata: raw, colorscale: 'Viridis',
      colorbar: { title: { text: log ? `log10 ${unit}` : unit } },
      hovertemplate: 'x %{x:.4g}<br>y %{y:.4g}<br>%{customdata:.3g} ' + unit + '<extra>click to compare</extra>',
    }, ...lines];
    layout.xaxis.range = cellRange(axes[0]);
    layout.yaxis.range = cellRange(axes[1]);
  } else {
    const y = grid.map((row) => row[0]);
    data = [{ type: 'scatter', mode: 'lines+markers', name: form.model, x: axes[0], y,
      line: { color: COLOR[form.model] }, hovertemplate: '%{x:.4g}: %{y:.3g} ' + unit + '<extra>click to compare</extra>' }, ...lines];
    if (log) layout.yaxis.type = 'log';
    layout.yaxis2 = { overlaying: 'y', range: [0, 1], visible: false };
  }
  Plotly.react('plot-map', data, layout, plotConfig);
  $('map-note').textContent = notes.join(' ');
  const gd = $('plot-map');
  if (!gd.mapClickBound) {
    gd.on('plotly_click', (ev) => {
      const p = ev.points && ev.points[0];
      if (p && p.data && (p.data.type === 'heatmap' || p.curveNumber === 0)) openCell(p.x, p.data.type === 'heatmap' ? p.y : null);
    });
    gd.mapClickBound = true;
  }
}

// One row per cell: the swept values, then the metric.
function mapCsv(res) {
  const { form, axes, grid } = res;
  const head = [...form.params.map((p) => p.path), `${form.model}_${form.metric}`];
  const lines = [head.join(',')];
  axes[0].forEach((x, i) => {
    if (axes.length > 1) axes[1].forEach((y, j) => lines.push(`${x},${y},${grid[i][j]}`));
    else lines.push(`${x},${grid[i][0]}`);
  });
  return `${lines.join('\n')}\n`;
}

// The scenario of one cell, in the comparison view.
function openCell(x, y) {
  const res = mapState.result;
  if (!res) return;
  const req = JSON.parse(JSON.stringify(res.base));
  setPointer(req, res.form.params[0].path, x);
  if (y !== null && res.form.params.length > 1) setPointer(req, res.form.params[1].path, y);
  req.models = ['exact', res.form.model];
  if (res.form.model !== 'approximate_nonholonomic') req.models.push('approximate_nonholonomic');
  req.samples = readRequest().samples;
  fillForm(req);
  showView('compare');
  app.presetId = null;
  runScenario();
}

// A shared map link (#map=...): the base into the form, the sweep into the
// map form, then run it.  Called by app.js's init instead of the first preset.
window.mecanumMapFromUrl = async function mapFromUrl() {
  const m = /#map=([A-Za-z0-9_-]+)/.exec(location.hash);
  if (!m) return false;
  let spec;
  try {
    spec = decodeScenario(m[1]);
  } catch (e) {
    mapStatus(`The link's map could not be read: ${e.message}`, 'error');
    showView('map');
    return true;
  }
  fillForm(spec.base);
  showView('map');
  (spec.parameters || []).slice(0, 2).forEach((p, a) => {
    $(`map-path-${a}`).value = p.path;
    $(`map-from-${a}`).value = p.from;
    $(`map-to-${a}`).value = p.to;
    $(`map-steps-${a}`).value = p.steps;
  });
  $('map-use-1').checked = (spec.parameters || []).length > 1;
  $('map-use-1').dispatchEvent(new Event('change'));
  if (spec.metric) $('map-metric').value = spec.metric;
  if (spec.model) $('map-model').value = spec.model;
  await runMap();
  return true;
};

function initMap() {
  $('tab-compare').addEventListener('click', () => showView('compare'));
  $('tab-map').addEventListener('click', () => showView('map'));
  $('map-form').addEventListener('submit', (e) => { e.preventDefault(); runMap(); });
  $('map-cancel').addEventListener('click', () => { if (mapState.running) mapState.running.abort(); });
  $('map-use-1').addEventListener('change', (e) => {
    document.querySelectorAll('#map-param-1 select, #map-param-1 .grid3 input').forEach((el) => { el.disabled = !e.target.checked; });
  });
  $('map-csv').addEventListener('click', () => {
    if (mapState.result) download('divergence-map.csv', new Blob([mapCsv(mapState.result)], { type: 'text/csv' }));
  });
  $('map-link').addEventListener('click', async () => {
    try {
      await navigator.clipboard.writeText(location.href);
      mapStatus('Link copied: it reproduces this map.');
    } catch {
      mapStatus(`Copy this link: ${location.href}`);
    }
  });
  $('map-log').addEventListener('change', () => { if (mapState.result) drawMap(mapState.result); });
  refreshParameterLists();
}

initMap();
