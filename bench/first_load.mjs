// The page's first load on a slow link (issue 25): two page trees side by
// side, in Debian's chromium.
//
// Usage: node bench/first_load.mjs BEFORE_STATIC AFTER_STATIC [SERVER] [ROUNDS]
//   BEFORE_STATIC, AFTER_STATIC: static/ folders with node_modules (npm ci),
//   e.g. a main checkout's and this one's; SERVER: the mecanum-server binary
//   serving both (default build-dev/server/mecanum-server); ROUNDS: loads of
//   each, alternated (default 3).
// The link: chromium's CDP throttling, 1.6 Mbit/s down, 0.75 Mbit/s up,
// 150 ms round trip (Network.emulateNetworkConditions; Lighthouse's "slow
// 4G"), the CPU slowed 4x (Emulation.setCPUThrottlingRate), a 390x844
// viewport, an empty cache (a new browser context per load).
// Times are from the navigation's start (performance.now() in the page):
//   buttons:    the first preset button is in the DOM;
//   first plot: the first of the comparison's plots holds a line drawn from
//               the reply (a Plotly scatter path with points);
//   done:       the status says "Done" (every plot drawn).
// (When single files arrived is not printed: the page's resource timing
// and CDP's event timestamps disagreed by seconds under throttling.)
// Bytes: chromium's encodedDataLength (headers and body as received) of
// every request up to the first plot, assets and API replies apart.
// Needs tests/browser's node_modules (playwright-core).
import { createRequire } from 'node:module';
import { spawn } from 'node:child_process';
import { mkdtempSync, readFileSync, existsSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const require = createRequire(new URL('../tests/browser/package.json', import.meta.url));
const { chromium } = require('playwright-core');

const [beforeDir, afterDir, serverBin = 'build-dev/server/mecanum-server', roundsArg = '3'] = process.argv.slice(2);
if (!beforeDir || !afterDir) throw new Error('usage: node bench/first_load.mjs BEFORE_STATIC AFTER_STATIC [SERVER] [ROUNDS]');
const ROUNDS = Number(roundsArg);
const LINK = { offline: false, latency: 150, downloadThroughput: 1.6e6 / 8, uploadThroughput: 0.75e6 / 8 };
const CPU_SLOWDOWN = 4;

async function startServer(staticDir) {
  const portFile = join(mkdtempSync(join(tmpdir(), 'first-load-')), 'port');
  const proc = spawn(serverBin, ['--port', '0', '--port-file', portFile, '--static', staticDir, '--quiet', '--workers', '2'],
    { stdio: ['ignore', 'ignore', 'inherit'] });
  for (let i = 0; i < 1000; i++) {
    if (existsSync(portFile) && Number(readFileSync(portFile, 'utf8')) > 0) return { proc, port: Number(readFileSync(portFile, 'utf8')) };
    await new Promise((r) => setTimeout(r, 10));
  }
  proc.kill('SIGKILL');
  throw new Error(`${serverBin} did not start`);
}

// In the page, before any of its scripts: the times the buttons and the first plot appear.
function watchMarks() {
  window.firstLoad = {};
  const seen = () => {
    const m = window.firstLoad;
    if (!m.buttons && document.querySelector('#presets button')) m.buttons = performance.now();
    if (!m.plot && [...document.querySelectorAll('#results .plot .scatterlayer path.js-line')].some((p) => (p.getAttribute('d') || '').length > 10)) m.plot = performance.now();
    if (!m.done && /^Done/.test((document.getElementById('status') || {}).textContent || '')) m.done = performance.now();
  };
  new MutationObserver(seen).observe(document, { subtree: true, childList: true, attributes: true, characterData: true });
}

async function load(browser, port) {
  const context = await browser.newContext({ viewport: { width: 390, height: 844 } });
  const page = await context.newPage();
  const cdp = await context.newCDPSession(page);
  const reqs = new Map();
  let frozen = null; // the requests' bytes at the first plot
  cdp.on('Network.requestWillBeSent', (e) => reqs.set(e.requestId, { path: new URL(e.request.url).pathname, bytes: 0 }));
  cdp.on('Network.loadingFinished', (e) => { const r = reqs.get(e.requestId); if (r) r.bytes = e.encodedDataLength; });
  await cdp.send('Network.enable');
  await cdp.send('Network.emulateNetworkConditions', LINK);
  await cdp.send('Emulation.setCPUThrottlingRate', { rate: CPU_SLOWDOWN });
  await page.addInitScript(watchMarks);
  await page.goto(`http://127.0.0.1:${port}/`, { waitUntil: 'commit' });
  await page.waitForFunction(() => window.firstLoad && window.firstLoad.plot, null, { timeout: 180000, polling: 100 });
  frozen = [...reqs.values()].map((r) => ({ ...r }));
  await page.waitForFunction(() => window.firstLoad.done, null, { timeout: 180000, polling: 100 });
  const marks = await page.evaluate(() => window.firstLoad);
  await context.close();
  const sum = (f) => frozen.filter(f).reduce((s, r) => s + r.bytes, 0);
  return { ...marks, assets: sum((r) => !r.path.startsWith('/api/')), api: sum((r) => r.path.startsWith('/api/')), requests: frozen.length };
}

const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];

const servers = { before: await startServer(beforeDir), after: await startServer(afterDir) };
const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
});
const runs = { before: [], after: [] };
try {
  for (let i = 0; i < ROUNDS; i++)
    for (const k of ['before', 'after']) runs[k].push(await load(browser, servers[k].port));
} finally {
  await browser.close();
  for (const s of Object.values(servers)) s.proc.kill('SIGTERM');
}
const rows = [
  ['preset buttons, s', (r) => r.buttons / 1000, 2], ['first plot, s', (r) => r.plot / 1000, 2], ['all plots (Done), s', (r) => r.done / 1000, 2],
  ['assets to first plot, kB', (r) => r.assets / 1000, 1], ['API replies to first plot, kB', (r) => r.api / 1000, 1],
  ['total to first plot, kB', (r) => (r.assets + r.api) / 1000, 1], ['requests to first plot', (r) => r.requests, 0],
];
console.log(`# first load, 1.6/0.75 Mbit/s, 150 ms RTT, CPU /${CPU_SLOWDOWN}, 390x844; median of ${ROUNDS} (each run)`);
console.log(`${'quantity'.padEnd(32)}${'before'.padStart(34)}${'after'.padStart(34)}`);
for (const [name, f, d] of rows) {
  const cell = (k) => `${median(runs[k].map(f)).toFixed(d)} (${runs[k].map((r) => f(r).toFixed(d)).join(' ')})`;
  console.log(`${name.padEnd(32)}${cell('before').padStart(34)}${cell('after').padStart(34)}`);
}
