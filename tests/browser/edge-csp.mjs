// The page behind the nginx edge (docker/nginx.conf) in Debian's chromium:
// it must run with no violation of the edge's Content-Security-Policy.
// Run by docker/test.sh, not by run.sh (it needs the compose stack):
//   node tests/browser/edge-csp.mjs http://127.0.0.1:8080 ARTIFACT_DIR
// Listens for securitypolicyviolation events (registered before any script
// of the page runs) and for chromium's "Refused to ..." console errors, at
// 1280 and 390 px wide, while the page simulates, animates and draws a
// divergence map.  Prints one line per violation; exits 1 on any.
import { chromium } from 'playwright-core';
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';

const [base, artifacts = '/tmp/mecanum-edge-csp'] = process.argv.slice(2);
if (!base) throw new Error('usage: edge-csp.mjs BASE_URL [ARTIFACT_DIR]');
mkdirSync(artifacts, { recursive: true });

const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--no-first-run'],
});
const problems = [];
const done = (page, id) => page.waitForFunction((el) => /^Done/.test(document.getElementById(el).textContent), id, { timeout: 60000 });
try {
  for (const width of [1280, 390]) {
    const context = await browser.newContext({ viewport: { width, height: 900 } });
    const page = await context.newPage();
    await page.addInitScript(() => {
      window.cspViolations = [];
      document.addEventListener('securitypolicyviolation', (e) =>
        window.cspViolations.push(`${e.violatedDirective} blocked ${e.blockedURI || 'inline'} at ${e.sourceFile}:${e.lineNumber}`));
    });
    page.on('console', (m) => { if (/Content Security Policy|Refused to/i.test(m.text())) problems.push(`${width} px console: ${m.text()}`); });
    page.on('pageerror', (e) => problems.push(`${width} px pageerror: ${e.message}`));
    const response = await page.goto(`${base}/`);
    const csp = response.headers()['content-security-policy'] || '';
    if (!/default-src 'none'/.test(csp)) problems.push(`${width} px: the page came without the edge's CSP (${csp || 'none'})`);
    await done(page, 'status');
    await page.click('#play');
    await page.waitForFunction(() => Number(document.getElementById('scrubber').value) >= 5);
    await page.click('#play');
    await page.click('#tab-map');
    for (const a of [0, 1]) await page.fill(`#map-steps-${a}`, '3');
    await page.click('#map-run');
    await done(page, 'map-status');
    await page.screenshot({ path: join(artifacts, `edge-csp-${width}.png`), fullPage: false });
    for (const v of await page.evaluate(() => window.cspViolations)) problems.push(`${width} px violation: ${v}`);
    await context.close();
  }
} finally {
  await browser.close();
}
for (const p of problems) console.log(p);
console.log(`edge-csp: ${problems.length} violations or errors at 1280 and 390 px`);
process.exit(problems.length ? 1 : 0);
