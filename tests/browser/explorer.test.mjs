// Browser tests of the explorer page: Debian's chromium driven by
// playwright-core, against the real mecanum-server on an ephemeral port.
//
// Environment: MECANUM_SERVER (server binary), MECANUM_STATIC (static dir),
// ARTIFACT_DIR (where screenshots go; under the build directory).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync, mkdirSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const SERVER = process.env.MECANUM_SERVER;
const STATIC = process.env.MECANUM_STATIC;
const ARTIFACTS = process.env.ARTIFACT_DIR || join(tmpdir(), 'mecanum-artifacts');
let server, port, browser;

async function startServer() {
  const dir = mkdtempSync(join(tmpdir(), 'mecanum-browser-'));
  const portFile = join(dir, 'port');
  const proc = spawn(SERVER, ['--port', '0', '--port-file', portFile, '--static', STATIC, '--quiet', '--workers', '2'],
    { stdio: ['ignore', 'inherit', 'inherit'] });
  for (let i = 0; i < 500; i++) {
    if (existsSync(portFile)) {
      const p = Number(readFileSync(portFile, 'utf8'));
      if (p > 0) return [proc, p];
    }
    await new Promise((r) => setTimeout(r, 10));
  }
  proc.kill('SIGKILL');
  throw new Error('server did not start');
}

before(async () => {
  assert.ok(SERVER && STATIC, 'set MECANUM_SERVER and MECANUM_STATIC');
  mkdirSync(ARTIFACTS, { recursive: true });
  [server, port] = await startServer();
  browser = await chromium.launch({
    executablePath: '/usr/bin/chromium',
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', '--no-first-run'],
  });
});

after(async () => {
  if (browser) await browser.close();
  if (server) {
    const done = new Promise((r) => server.on('exit', (code) => r(code)));
    server.kill('SIGTERM');
    assert.equal(await done, 0, 'server exits 0 after SIGTERM');
  }
});

// A page with console errors and failed requests recorded.
async function openPage(path = '/') {
  const context = await browser.newContext({ viewport: { width: 1400, height: 1000 }, acceptDownloads: true });
  const page = await context.newPage();
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => problems.push(`pageerror: ${e.message}`));
  page.on('requestfailed', (r) => problems.push(`requestfailed: ${r.url()}`));
  page.on('response', (r) => { if (r.status() >= 400 && !r.url().includes('/api/')) problems.push(`HTTP ${r.status()}: ${r.url()}`); });
  await page.goto(`http://127.0.0.1:${port}${path}`);
  return { page, context, problems };
}

const waitDone = (page) => page.waitForFunction(() => /^Done/.test(document.getElementById('status').textContent), null, { timeout: 30000 });

// Number of line traces Plotly drew in a plot, and the on-screen extent (px)
// of the largest (Plotly drops collinear points, so points are no measure).
async function plotLines(page, id) {
  return page.evaluate((pid) => {
    const paths = [...document.querySelectorAll(`#${pid} .scatterlayer .trace path.js-line`)];
    const extent = paths.map((p) => { const b = p.getBBox(); return Math.max(b.width, b.height); });
    return { traces: paths.length, extent: Math.max(0, ...extent) };
  }, id);
}

// Pixels of each model colour on the animation canvas.
async function canvasColours(page) {
  return page.evaluate(() => {
    const cv = document.getElementById('robot-view');
    const d = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
    const want = { exact: [0x1b, 0x5e, 0x20], approximate: [0xc6, 0x28, 0x28], approximate_nonholonomic: [0x15, 0x65, 0xc0] };
    const count = { exact: 0, approximate: 0, approximate_nonholonomic: 0, nonWhite: 0 };
    for (let i = 0; i < d.length; i += 4) {
      if (d[i] < 250 || d[i + 1] < 250 || d[i + 2] < 250) count.nonWhite++;
      for (const [m, c] of Object.entries(want))
        if (Math.abs(d[i] - c[0]) < 40 && Math.abs(d[i + 1] - c[1]) < 40 && Math.abs(d[i + 2] - c[2]) < 40) count[m]++;
    }
    return count;
  });
}

test('every preset loads with one click, runs, and draws plots and the top view', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  const ids = await page.$$eval('#presets button', (bs) => bs.map((b) => b.dataset.preset));
  assert.ok(ids.includes('figure4') && ids.includes('figure6') && ids.includes('figure7'), ids.join());
  assert.ok(ids.length >= 5);
  for (const id of ids) {
    await page.evaluate(() => { document.getElementById('status').textContent = ''; });
    await page.click(`#presets button[data-preset="${id}"]`);
    await waitDone(page);
    const path = await plotLines(page, 'plot-path');
    assert.equal(path.traces, 3, `${id}: three models on the trajectory plot`);
    assert.ok(path.extent > 100, `${id}: the path spans ${path.extent} px`);
    for (const plot of ['plot-xy', 'plot-psi', 'plot-wheels', 'plot-energy', 'plot-residual', 'plot-divergence'])
      assert.ok((await plotLines(page, plot)).traces > 0, `${id}: ${plot} drew`);
    const px = await canvasColours(page);
    assert.ok(px.nonWhite > 2000, `${id}: canvas drew ${px.nonWhite} pixels`);
    assert.ok(px.exact > 50 && px.approximate_nonholonomic > 20, `${id}: model colours on canvas ${JSON.stringify(px)}`);
    if (id === 'figure4') {
      await page.screenshot({ path: join(ARTIFACTS, 'figure4-comparison.png'), fullPage: true });
      await page.evaluate(() => { const s = document.getElementById('scrubber'); s.value = '900'; s.dispatchEvent(new Event('input')); });
      await page.locator('#robot-view').screenshot({ path: join(ARTIFACTS, 'figure4-topview.png') });
      // the circle and the spiral end far apart: the divergence summary says so
      const summary = await page.textContent('#summary');
      assert.match(summary, /approximate: ends [0-9.e-]+ m from exact/);
    }
  }
  assert.deepEqual(problems, []);
  await context.close();
});

test('switching models overlays them; one model runs alone', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  await page.uncheck('input[value="approximate_nonholonomic"]');
  await page.click('#run');
  await waitDone(page);
  assert.equal((await plotLines(page, 'plot-path')).traces, 2);
  await page.uncheck('input[value="approximate"]');
  await page.click('#run');
  await waitDone(page);
  assert.equal((await plotLines(page, 'plot-path')).traces, 1);
  assert.equal((await plotLines(page, 'plot-forces')).traces, 4, 'exact alone shows F1..F4');
  await page.check('input[value="approximate"]');
  await page.check('input[value="approximate_nonholonomic"]');
  await page.click('#run');
  await waitDone(page);
  assert.equal((await plotLines(page, 'plot-path')).traces, 3);
  assert.deepEqual(problems, []);
  await context.close();
});

test("an invalid field shows the server's message next to it", async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  await page.click('summary:has-text("Robot parameters")');
  await page.fill('#robot-m0', '-3');
  await page.click('#run');
  await page.waitForSelector('#robot-m0[aria-invalid="true"]');
  const msg = await page.locator('#robot-m0 + .field-error').textContent();
  assert.match(msg, /robot\.m0 must be positive/);
  assert.match(await page.textContent('#status'), /refused/);
  // a knot out of order, in the piecewise editor
  await page.fill('#robot-m0', '3.1');
  await page.selectOption('#torque-type', 'piecewise_constant');
  await page.fill('[data-field="torques.t[1]"]', '0');
  await page.click('#run');
  await page.waitForSelector('[data-field="torques.t[1]"][aria-invalid="true"]');
  assert.match(await page.textContent('#torque-editor .field-error'), /torques\.t\[1\] must be greater/);
  await context.close();
});

test('a shared URL reproduces the scenario', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  await page.click('#presets button[data-preset="sine"]');
  await waitDone(page);
  await page.fill('#time-t_end', '2.5');
  await page.fill('[data-field="torques.amplitude[2]"]', '0.3');
  await page.click('#run');
  await waitDone(page);
  const url = page.url();
  assert.match(url, /#scenario=/);
  const first = await page.evaluate(() => window.mecanumApp.response.runs.exact.series.x.slice(-3));
  const other = await openPage(new URL(url).pathname + new URL(url).hash);
  await waitDone(other.page);
  assert.equal(await other.page.inputValue('#time-t_end'), '2.5');
  assert.equal(await other.page.inputValue('[data-field="torques.amplitude[2]"]'), '0.3');
  const again = await other.page.evaluate(() => window.mecanumApp.response.runs.exact.series.x.slice(-3));
  assert.deepEqual(again, first);
  assert.deepEqual(other.problems, []);
  await other.context.close();
  await context.close();
});

test('CSV and JSON downloads contain the series', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  const [csv] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
  const text = readFileSync(await csv.path(), 'utf8');
  const lines = text.trim().split('\n');
  assert.match(lines[0], /^model,t,x,y,psi,v_xi,v_eta,omega,w1,w2,w3,w4,M1,M2,M3,M4,kinetic_energy,work,constraint_residual/);
  assert.equal(lines.length, 1 + 3 * 2001, 'three runs of 2001 samples');
  const [json] = await Promise.all([page.waitForEvent('download'), page.click('#download-json')]);
  const doc = JSON.parse(readFileSync(await json.path(), 'utf8'));
  assert.equal(doc.response.runs.exact.series.t.length, 2001);
  assert.deepEqual(doc.request.models, ['exact', 'approximate', 'approximate_nonholonomic']);
  // each plot can be saved as PNG (Plotly's modebar button, generated in the page)
  await page.hover('#plot-path');
  const [png] = await Promise.all([page.waitForEvent('download'),
    page.click('#plot-path .modebar-btn[data-title="Download plot as a PNG"]')]);
  const head = readFileSync(await png.path()).subarray(0, 8);
  assert.deepEqual([...head], [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a], 'a PNG file');
  await context.close();
});

test('the animation plays and the scrubber moves the robots and the plot cursors', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  const before0 = await page.evaluate(() => document.getElementById('robot-view').toDataURL());
  await page.click('#play');
  await page.waitForTimeout(700);
  await page.click('#play'); // pause
  const idx = Number(await page.inputValue('#scrubber'));
  assert.ok(idx > 0, `scrubber advanced to ${idx}`);
  assert.notEqual(await page.evaluate(() => document.getElementById('robot-view').toDataURL()), before0);
  await page.locator('#scrubber').focus();
  await page.keyboard.press('End');
  assert.equal(await page.inputValue('#scrubber'), '2000');
  assert.match(await page.textContent('#time-label'), /t = 4\.000 s/);
  const cursor = await page.evaluate(() => document.getElementById('plot-psi').layout.shapes[0].x0);
  assert.equal(cursor, 4);
  assert.deepEqual(problems, []);
  await context.close();
});

test('a busy server (503) is retried politely and said so', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  let refused = 0;
  await page.route('**/api/v1/compare', async (route) => {
    if (refused++ === 0)
      return route.fulfill({ status: 503, headers: { 'Retry-After': '1', 'Content-Type': 'application/json' },
        body: '{"error":{"code":"busy","message":"all workers are busy"}}' });
    return route.continue();
  });
  await page.click('#run');
  await page.waitForFunction(() => /busy.*retrying/.test(document.getElementById('status').textContent));
  await waitDone(page);
  assert.equal(refused, 2);
  await context.close();
});

const setField = (page, field, value) => page.fill(`[data-field="${field}"]`, String(value));

test('the divergence map runs in parallel parts, draws the coincidence line, and a click opens the cell', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  // base M1 = M4 = 0.1, M2 = M3 swept: (79) M1 + M3 = M2 + M4 is the diagonal M3 = M2
  await page.selectOption('#torque-type', 'constant');
  for (const [i, v] of [0.1, 0, 0, 0.1].entries()) await setField(page, `torques.values[${i}]`, v);
  await setField(page, 't_end', 3);
  await page.click('#tab-map');
  assert.equal(await page.isVisible('#map-view'), true);
  assert.equal(await page.isVisible('#results'), false);
  await page.selectOption('#map-path-0', '/torques/values/1');
  await page.selectOption('#map-path-1', '/torques/values/2');
  for (const a of [0, 1]) {
    await page.fill(`#map-from-${a}`, '-0.1');
    await page.fill(`#map-to-${a}`, '0.1');
    await page.fill(`#map-steps-${a}`, '9');
  }
  const sweeps = [];
  page.on('request', (r) => { if (r.url().endsWith('/api/v1/sweep')) sweeps.push(JSON.parse(r.postData())); });
  await page.click('#map-run');
  await page.waitForFunction(() => /^Done/.test(document.getElementById('map-status').textContent), null, { timeout: 60000 });
  assert.equal(await page.$eval('#map-progress', (p) => p.value), 1);
  assert.ok(sweeps.length > 1, `split into ${sweeps.length} sub-sweeps`);
  // the parts cover the first axis exactly once, in order
  const sent = sweeps.flatMap((s) => s.parameters[0].values);
  assert.equal(sent.length, 9);
  const m = await page.evaluate(() => ({ axes: window.mecanumApp.map.result.axes, grid: window.mecanumApp.map.result.grid,
    lines: window.mecanumApp.map.lines }));
  assert.equal(m.grid.length, 9);
  let on = 0, off = Infinity;
  for (let i = 0; i < 9; i++)
    for (let j = 0; j < 9; j++) {
      if (i === j) on = Math.max(on, m.grid[i][j]);
      else off = Math.min(off, m.grid[i][j]);
    }
  assert.ok(on < 1e-6, `on the line (79) the models coincide: ${on} m`);
  assert.ok(off > 1e-4, `off it they do not: ${off} m`);
  const l79 = m.lines.find((l) => l.name.startsWith('(79)'));
  assert.ok(l79, `coincidence line drawn: ${JSON.stringify(m.lines)}`);
  // over the whole map, half a cell (0.0125) beyond the outer values
  assert.ok(Math.abs(l79.x[0] + 0.1125) < 1e-12 && Math.abs(l79.x[1] - 0.1125) < 1e-12, `x: ${l79.x}`);
  assert.ok(Math.abs(l79.y[0] - l79.x[0]) < 1e-12 && Math.abs(l79.y[1] - l79.x[1]) < 1e-12, `y = x: ${l79.y}`);
  assert.ok(await page.$('#plot-map .heatmaplayer image, #plot-map .hm image'), 'heatmap drawn');
  assert.ok((await plotLines(page, 'plot-map')).extent > 200, 'the line spans the map');
  await page.locator('#map-view').screenshot({ path: join(ARTIFACTS, 'divergence-map.png') });
  const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#map-csv')]);
  const csv = readFileSync(await dl.path(), 'utf8').trim().split('\n');
  assert.equal(csv[0], '/torques/values/1,/torques/values/2,approximate_final_position');
  assert.equal(csv.length, 1 + 81);
  assert.equal(Number(csv[1 + 6 * 9 + 2].split(',')[2]), m.grid[6][2], 'cell (6, 2) in the CSV');

  // the map is in the URL: a new page reproduces it
  assert.match(page.url(), /#map=/);
  const shared = await context.newPage();
  await shared.goto(page.url());
  await shared.waitForFunction(() => /^Done/.test(document.getElementById('map-status').textContent), null, { timeout: 60000 });
  assert.equal(await shared.isVisible('#map-view'), true);
  assert.deepEqual(await shared.evaluate(() => window.mecanumApp.map.result.grid), m.grid);
  assert.equal(await shared.inputValue('[data-field="torques.values[3]"]'), '0.1');
  await shared.close();

  // click the cell M2 = axes[0][6], M3 = axes[1][2]
  const [x, y] = [m.axes[0][6], m.axes[1][2]];
  const pos = await page.evaluate(([cx, cy]) => {
    const gd = document.getElementById('plot-map');
    const xa = gd._fullLayout.xaxis, ya = gd._fullLayout.yaxis;
    const box = gd.querySelector('.nsewdrag').getBoundingClientRect();
    return { x: box.left + xa.l2p(cx), y: box.top + ya.l2p(cy) };
  }, [x, y]);
  await page.evaluate(() => { document.getElementById('status').textContent = ''; });
  await page.mouse.click(pos.x, pos.y);
  await waitDone(page);
  assert.equal(await page.isVisible('#results'), true);
  assert.equal(Number(await page.inputValue('[data-field="torques.values[1]"]')), x);
  assert.equal(Number(await page.inputValue('[data-field="torques.values[2]"]')), y);
  assert.equal(Number(await page.inputValue('[data-field="torques.values[0]"]')), 0.1);
  assert.equal((await plotLines(page, 'plot-path')).traces, 3, 'the comparison ran');
  assert.deepEqual(problems, []);
  await context.close();
});

test('a map can be cancelled, and a bad range is refused at its field', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  await page.click('#tab-map');
  await page.fill('#map-steps-0', '1');
  await page.click('#map-run');
  await page.waitForFunction(() => /ranges/.test(document.getElementById('map-status').textContent));
  assert.match(await page.textContent('#map-param-0 .field-error'), /steps/);
  await page.fill('#map-steps-0', '60');
  await page.fill('#map-steps-1', '60');
  await page.click('#map-run');
  await page.waitForFunction(() => document.getElementById('map-progress').value > 0, null, { timeout: 30000 });
  await page.click('#map-cancel');
  await page.waitForFunction(() => /^Cancelled/.test(document.getElementById('map-status').textContent));
  assert.ok(await page.$eval('#map-progress', (p) => p.value) < 1);
  assert.equal(await page.isEnabled('#map-run'), true);

  // one parameter: a line, and (79) picks one value of it. Figure 4's
  // torques (0.05, M2, -0.05, 0.2): M1 + M3 = M2 + M4 at M2 = -0.2
  await page.uncheck('#map-use-1');
  assert.equal(await page.isEnabled('#map-steps-1'), false);
  await page.selectOption('#map-path-0', '/torques/values/1');
  await page.fill('#map-from-0', '-0.3');
  await page.fill('#map-to-0', '0.1');
  await page.fill('#map-steps-0', '9');
  await page.click('#map-run');
  await page.waitForFunction(() => /^Done/.test(document.getElementById('map-status').textContent), null, { timeout: 60000 });
  const m = await page.evaluate(() => ({ axes: window.mecanumApp.map.result.axes, grid: window.mecanumApp.map.result.grid,
    lines: window.mecanumApp.map.lines }));
  assert.equal(m.axes.length, 1);
  const at = m.axes[0].findIndex((v) => Math.abs(v + 0.2) < 1e-12);
  assert.ok(at >= 0, `M2 = -0.2 is on the axis: ${m.axes[0]}`);
  m.grid.forEach((row, i) => (i === at ? assert.ok(row[0] < 1e-6, `zero at M2 = -0.2: ${row[0]}`)
    : assert.ok(row[0] > 1e-4, `not zero at M2 = ${m.axes[0][i]}: ${row[0]}`)));
  const l79 = m.lines.find((l) => l.name.startsWith('(79)'));
  assert.ok(l79 && Math.abs(l79.x[0] + 0.2) < 1e-12 && l79.x[0] === l79.x[1], `vertical line at -0.2: ${JSON.stringify(m.lines)}`);
  assert.equal((await plotLines(page, 'plot-map')).traces, 2, 'the divergence line and the condition');
  await context.close();
});
