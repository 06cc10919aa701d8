// Live drag (issue 25): how often the page redraws while a torque slider is
// dragged across its range in 2 s, and how far each redraw lags behind the
// slider: from the input event whose state a redraw shows (its timeStamp)
// to the end of that redraw's Plotly.react calls (live.js records both).
// Debian's chromium via playwright-core (tests/browser/node_modules), the
// laptop viewport 1280 x 800, against a mecanum-server it starts.
//
//   node bench/live_drag.mjs [--repeat 2]
//   MECANUM_SERVER (default build-dev/server/mecanum-server), MECANUM_STATIC (static/)
//
// Prints, per view (what is on screen under the live panel), layout (the
// page's drag redraw, or a full run's layout with legend and automargins)
// and repeat:
// redraws per second over the drag, the lag's median and p95, the sends and
// their outcomes (drawn, superseded by the server, too old to draw), then
// the server's mecanum_live_* metrics and `uptime`.
import { spawn, execSync } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = join(dirname(fileURLToPath(import.meta.url)), '..');
const { chromium } = await import(join(root, 'tests/browser/node_modules/playwright-core/index.mjs'));
const SERVER = process.env.MECANUM_SERVER || join(root, 'build-dev/server/mecanum-server');
const STATIC = process.env.MECANUM_STATIC || join(root, 'static');
const repeat = Number((process.argv.indexOf('--repeat') > 0 && process.argv[process.argv.indexOf('--repeat') + 1]) || 2);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function startServer() {
  const dir = mkdtempSync(join(tmpdir(), 'live-drag-'));
  const portFile = join(dir, 'port');
  const proc = spawn(SERVER, ['--port', '0', '--port-file', portFile, '--static', STATIC, '--quiet', '--workers', '2'], { stdio: 'inherit' });
  for (let i = 0; i < 500; i++) {
    if (existsSync(portFile) && Number(readFileSync(portFile, 'utf8')) > 0) return [proc, Number(readFileSync(portFile, 'utf8'))];
    await sleep(10);
  }
  throw new Error('server did not start');
}

// What is on screen under the live panel: the element scrolled to just below it.
const VIEWS = {
  'top view': 'robot-view',
  'trajectory + x(t)': 'plot-path',
};

const quantile = (a, q) => { const s = [...a].sort((x, y) => x - y); return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN; };

async function dragOnce(page) {
  await page.evaluate(() => { window.benchDraws = []; });
  const box = await page.locator('#live-sliders input[data-live-field="torques.values[0]"]').boundingBox();
  const y = box.y + box.height / 2, moves = 100, span = 2000;
  await page.mouse.move(box.x + 2, y);
  await page.mouse.down();
  const t0 = Date.now();
  for (let k = 0; k <= moves; k++) {
    const wait = t0 + (k * span) / moves - Date.now();
    if (wait > 0) await sleep(wait);
    await page.mouse.move(box.x + 2 + ((box.width - 4) * k) / moves, y);
  }
  const dragMs = Date.now() - t0;
  // the drag's replies still on their way are drawn before the release
  await sleep(300);
  const r = await page.evaluate(() => {
    const log = window.mecanumApp.live.log, gen = window.benchDraws;
    return { draws: gen, sent: log.length, outcomes: log.reduce((o, e) => ({ ...o, [e.outcome || 'none']: (o[e.outcome || 'none'] || 0) + 1 }), {}),
      first: log.length ? log[0].inputAt : 0, last: gen.length ? gen[gen.length - 1].drawnAt : 0 };
  });
  await page.evaluate(() => { window.mecanumApp.live.log.length = 0; document.getElementById('status').textContent = ''; });
  await page.mouse.up();
  await page.waitForFunction(() => /^Done/.test(document.getElementById('status').textContent), null, { timeout: 60000 })
    .catch(async (e) => { throw new Error(`${e.message}; status: ${await page.textContent('#status')}; live: ${await page.textContent('#live-line')}`); });
  const lags = r.draws.map((d) => d.drawnAt - d.inputAt);
  return { dragMs, perSecond: r.draws.length / ((r.last - r.first) / 1000), n: r.draws.length, median: quantile(lags, 0.5), p95: quantile(lags, 0.95),
    plots: quantile(r.draws.map((d) => d.plots.length), 0.5), sent: r.sent, outcomes: r.outcomes };
}

const [server, port] = await startServer();
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ['--headless', '--no-sandbox', '--disable-gpu'] });
try {
  const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
  await page.goto(`http://127.0.0.1:${port}/`);
  await page.waitForFunction(() => /^Done/.test(document.getElementById('status').textContent), null, { timeout: 60000 });
  await page.click('#live-toggle');
  await page.evaluate(() => document.getElementById('results').addEventListener('live-drawn', (e) => window.benchDraws.push(e.detail)));
  console.log('view               | layout   | repeat | drag ms | redraws | per s | lag median ms | lag p95 ms | drawn on screen | sends: outcomes');
  for (const [name, id] of Object.entries(VIEWS)) for (const layout of ['live', 'full']) {
    // live: the page's drag redraw (fixed margins, no legend); full: as a full run lays a plot out
    await page.evaluate((full) => { window.mecanumApp.liveGeometry = !full; }, layout === 'full');
    for (let k = 0; k < repeat; k++) {
      await page.evaluate((pid) => {
        const panel = document.getElementById('live'), el = document.getElementById(pid);
        window.scrollTo(0, window.scrollY + el.getBoundingClientRect().top - panel.offsetHeight - 8);
      }, id);
      const r = await dragOnce(page);
      console.log(`${name.padEnd(18)} | ${layout.padEnd(8)} | ${k + 1}      | ${r.dragMs}    | ${String(r.n).padStart(7)} | ${r.perSecond.toFixed(1).padStart(5)} | ${r.median.toFixed(0).padStart(13)} | ${r.p95.toFixed(0).padStart(10)} | ${r.plots} | ${r.sent}: ${JSON.stringify(r.outcomes)}`);
    }
  }
  const metrics = (await (await fetch(`http://127.0.0.1:${port}/metrics`)).text()).split('\n').filter((l) => l.startsWith('mecanum_live_'));
  console.log(metrics.length ? metrics.join('\n') : '(no mecanum_live_* metrics: this server has no live sessions)');
  console.log(`uptime: ${execSync('uptime').toString().trim()}`);
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
