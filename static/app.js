// A first explorer: load the server's presets, run one as a comparison,
// overlay the models' centre-of-mass paths with equal axes.  No external
// libraries; everything comes from this server.
'use strict';
const COLORS = { exact: '#1b5e20', approximate: '#c62828', approximate_nonholonomic: '#1565c0' };
const DASH = { exact: [], approximate: [], approximate_nonholonomic: [6, 6] };
const $ = (id) => document.getElementById(id);

function setStatus(text, isError) {
  $('status').textContent = text;
  $('status').className = isError ? 'error' : '';
}

function drawPaths(runs) {
  const cv = $('path'), ctx = cv.getContext('2d');
  ctx.clearRect(0, 0, cv.width, cv.height);
  let xmin = Infinity, xmax = -Infinity, ymin = Infinity, ymax = -Infinity;
  for (const r of Object.values(runs)) {
    for (const v of r.series.x) { xmin = Math.min(xmin, v); xmax = Math.max(xmax, v); }
    for (const v of r.series.y) { ymin = Math.min(ymin, v); ymax = Math.max(ymax, v); }
  }
  const span = Math.max(xmax - xmin, ymax - ymin, 1e-9) * 1.1; // equal axes
  const cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2, pad = 30, w = cv.width - 2 * pad;
  const px = (x) => pad + ((x - cx) / span + 0.5) * w;
  const py = (y) => cv.height - pad - ((y - cy) / span + 0.5) * w;
  ctx.strokeStyle = '#ddd'; ctx.lineWidth = 1; ctx.strokeRect(pad, pad, w, w);
  ctx.fillStyle = '#555'; ctx.font = '12px sans-serif';
  ctx.fillText(`x: ${(cx - span / 2).toFixed(3)} … ${(cx + span / 2).toFixed(3)} m`, pad, cv.height - 8);
  ctx.save(); ctx.translate(12, cv.height - pad); ctx.rotate(-Math.PI / 2);
  ctx.fillText(`y: ${(cy - span / 2).toFixed(3)} … ${(cy + span / 2).toFixed(3)} m`, 0, 0); ctx.restore();
  for (const [name, r] of Object.entries(runs)) {
    ctx.beginPath(); ctx.strokeStyle = COLORS[name]; ctx.setLineDash(DASH[name]); ctx.lineWidth = 2;
    r.series.x.forEach((x, i) => (i ? ctx.lineTo(px(x), py(r.series.y[i])) : ctx.moveTo(px(x), py(r.series.y[i]))));
    ctx.stroke();
  }
  ctx.setLineDash([]);
}

async function run(preset, button) {
  document.querySelectorAll('#presets button').forEach((b) => b.setAttribute('aria-pressed', String(b === button)));
  $('description').textContent = preset.description;
  setStatus('Running…');
  for (let attempt = 0; attempt < 5; attempt++) {
    const resp = await fetch('/api/v1/compare', {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(preset.request),
    });
    const body = await resp.json();
    if (resp.status === 503) {
      const wait = Number(resp.headers.get('Retry-After') || 1);
      setStatus(`The server is busy; retrying in ${wait} s…`);
      await new Promise((r) => setTimeout(r, wait * 1000));
      continue;
    }
    if (!resp.ok) { setStatus(`${body.error.message}${body.error.field ? ` (${body.error.field})` : ''}`, true); return; }
    drawPaths(body.runs);
    const rows = Object.entries(body.divergence).map(([m, d]) =>
      `<li><span class="${m}">${m}</span>: final distance from exact ${d.final_position.toExponential(3)} m, largest ${d.max_position.toExponential(3)} m</li>`);
    $('summary').innerHTML = `<ul>${rows.join('')}</ul>`;
    setStatus(`Done: ${Object.keys(body.runs).length} models, ${preset.request.samples} samples over ${preset.request.t_end} s.`);
    return;
  }
  setStatus('The server stayed busy; try again in a moment.', true);
}

async function init() {
  try {
    const resp = await fetch('/api/v1/presets');
    const { presets } = await resp.json();
    for (const p of presets) {
      const b = document.createElement('button');
      b.type = 'button'; b.textContent = p.title; b.setAttribute('aria-pressed', 'false');
      b.addEventListener('click', () => run(p, b).catch((e) => setStatus(String(e), true)));
      $('presets').appendChild(b);
    }
    if (presets.length) run(presets[0], $('presets').firstChild).catch((e) => setStatus(String(e), true));
  } catch (e) { setStatus(`Cannot load presets: ${e}`, true); }
}
init();
