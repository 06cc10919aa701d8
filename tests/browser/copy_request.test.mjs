// "Copy as curl" and "Copy as Python" (issue 26): the copied text is the
// exact request the page sent for the run shown, and running it gives the
// reply the page got (set-up in harness.mjs).  The Python script runs with
// Debian's python3 and the client in clients/python.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFile } from 'node:child_process';
import { join, resolve } from 'node:path';
import { promisify } from 'node:util';
import { ARTIFACTS, STATIC, openPage, waitDone } from './harness.mjs';

const run = promisify(execFile);
const CLIENT = resolve(STATIC, '..', 'clients', 'python');

// Every POST to the simulation endpoints, in the order sent.
function recordPosts(page, into) {
  page.on('request', (req) => {
    if (req.method() === 'POST' && /\/api\/v1\/(compare|simulate)$/.test(req.url())) into.push(req);
  });
}

// A reply without its wall-clock times (the only part two runs may differ in)
function withoutWallTime(reply) {
  return JSON.parse(reply, (k, v) => (k === 'wall_time_s' ? undefined : v));
}

async function copied(page, button) {
  await page.evaluate(() => { document.getElementById('status').textContent = ''; });
  await page.click(button);
  await page.waitForFunction(() => /for the run shown/.test(document.getElementById('status').textContent));
  const box = await page.inputValue('#copy-text');
  const clip = await page.evaluate(() => navigator.clipboard.readText());
  assert.equal(clip, box, 'the clipboard holds what the box shows');
  return box;
}

async function checkCopies(page, posts, path) {
  assert.ok(posts.length, 'the page POSTed its run');
  // the run's own request; the error bars' looser solves follow it (run_errors.js)
  const sent = { url: posts[0].url(), body: posts[0].postData(), reply: await (await posts[0].response()).text() };
  assert.ok(sent.url.endsWith(path), sent.url);
  const curl = await copied(page, '#copy-curl');
  assert.match(await page.textContent('#status'), new RegExp(`A curl command for the run shown \\(POST ${path.replace(/\//g, '\\/')}\\) is copied`));
  // the command carries the page's body byte for byte, to the page's URL
  assert.ok(curl.includes(`'${sent.body}'`), curl);
  assert.ok(curl.endsWith(`'${sent.url}'`), curl);
  const { stdout } = await run('bash', ['-c', curl], { maxBuffer: 64 << 20 });
  assert.deepEqual(withoutWallTime(stdout), withoutWallTime(sent.reply), 'curl gets the reply the page got');

  const script = await copied(page, '#copy-python');
  assert.match(script, new RegExp(`client\\.${path.split('/').pop()}\\(request\\)`));
  const py = `${script}\nimport json, sys\njson.dump(result.raw, sys.stdout)\n# and the body the client sends is the page's, value for value\nprint()\nprint(json.dumps(request))\n`;
  const out = (await run('/usr/bin/python3', ['-c', py], { env: { ...process.env, PYTHONPATH: CLIENT }, maxBuffer: 64 << 20 })).stdout.split('\n');
  assert.deepEqual(withoutWallTime(out[0]), withoutWallTime(sent.reply), 'the Python client gets the reply the page got');
  assert.deepEqual(JSON.parse(out[1]), JSON.parse(sent.body));
}

// Values no preset sends (booleans, null, quotes, non-ASCII, empty
// containers) survive both copies: the shell passes the body through
// unchanged, and Python reads the literal back to the same JSON.
async function checkQuoting(page) {
  const tricky = { models: ['exact'], on: true, off: false, none: null, s: 'it\'s "q" \\ é ✓ $HOME `x`',
    n: [1e-10, -0, 1.5e300, 2001, 0.1], nested: { a: [[1, 2], []], b: {} } };
  const body = JSON.stringify(tricky);
  const [curl, script] = await page.evaluate(async (b) => {
    const m = await import('/copy_request.js');
    return [m.curlCommand('http://h', '/api/v1/compare', b), m.pythonScript('http://h', '/api/v1/compare', b)];
  }, body);
  // curl's arguments as the shell hands them over, one per line
  const args = (await run('bash', ['-c', `curl() { printf '%s\\n' "$@"; }; ${curl}`])).stdout.split('\n');
  assert.deepEqual(args.slice(0, 6), ['-s', '-H', 'Content-Type: application/json', '--data-binary', body, 'http://h/api/v1/compare']);
  const py = `${script.replace(/^result = .*$/m, '')}\nimport json\nprint(json.dumps(request))\n`;
  const out = (await run('/usr/bin/python3', ['-c', py], { env: { ...process.env, PYTHONPATH: CLIENT } })).stdout;
  assert.deepEqual(JSON.parse(out), JSON.parse(body));
}

for (const width of [390, 1280]) {
  test(`copy as curl and as Python at ${width} px: the page's request, the page's reply`, async () => {
    const posts = [];
    const { page, context, problems } = await openPage('/', async (p) => {
      await p.setViewportSize({ width, height: 900 });
      await p.context().grantPermissions(['clipboard-read', 'clipboard-write']);
      recordPosts(p, posts);
    });
    await waitDone(page); // the page's first run, of the form's default scenario: its models, /compare
    await checkCopies(page, posts, '/api/v1/compare');
    await page.locator('#copy-text').scrollIntoViewIfNeeded();
    await page.screenshot({ path: join(ARTIFACTS, `copy-python-${width}.png`) });

    if (width !== 1280) { assert.deepEqual(problems, []); await context.close(); return; }
    // one model: the page sends /simulate, and so do the copies
    await page.uncheck('#models input[value="approximate"]');
    await page.uncheck('#models input[value="approximate_nonholonomic"]');
    posts.length = 0;
    await page.click('#run');
    await waitDone(page);
    assert.equal(await page.isHidden('#copy-text'), true, 'a new run hides the old copy');
    await checkCopies(page, posts, '/api/v1/simulate');
    await checkQuoting(page);
    assert.deepEqual(problems, []);
    await context.close();
  });
}
