// Review findings on the page, each tested here: the map's notes with
// motors, the map's parameter list following the Drive form, exports of
// the shown run after a failed one, server field paths in the student's
// words.  Set-up (server, browser) from harness.mjs.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { openPage, waitDone, openMapTab } from './harness.mjs';

const setField = (page, field, value) => page.fill(`[data-field="${field}"]`, String(value));
const mapDone = (page) => page.waitForFunction(() => /^Done/.test(document.getElementById('map-status').textContent), null, { timeout: 90000 });

// A small 1-D map (3 cells) over the first constant profile value of the drive.
async function smallDriveMap(page, kind, metric, model) {
  await page.selectOption('#drive-kind', kind);
  await setField(page, 't_end', 0.5);
  await openMapTab(page);
  const first = kind === 'voltage' ? '/drive/voltage/values/0' : '/drive/command/twist/values/0';
  await page.selectOption('#map-path-0', first);
  await page.fill('#map-from-0', kind === 'voltage' ? '10' : '0.5');
  await page.fill('#map-to-0', kind === 'voltage' ? '12' : '1');
  await page.fill('#map-steps-0', '3');
  if (await page.isChecked('#map-use-1')) await page.click('#map-use-1');
  await page.selectOption('#map-metric', metric);
  await page.selectOption('#map-model', model);
  await page.click('#map-run');
  await mapDone(page);
  return page.textContent('#map-note');
}

// A map of a gap the paper has zero says "every cell ... zero" only when
// no cell exceeds 3x its error bar (the map's documented rule), and
// otherwise how many do: counted here from the reply's grid and error.
async function zeroClaimFits(page, note) {
  const r = await page.evaluate(() => window.mecanumApp.map.result);
  const v = r.grid.flat(), e = r.error.flat(), n = v.filter((x, k) => x > 3 * e[k]).length;
  if (n) assert.match(note, new RegExp(`but ${n} of ${v.length} cells are above their error bars`), note);
  else assert.match(note, /every cell of this map is zero to solver accuracy/, note);
}

test('with motors the map\'s notes say when the given-torque facts (45), (55)-(58) hold', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  // voltage mode: M = aV - bw is linear, so both facts hold exactly for the same voltages
  let note = await smallDriveMap(page, 'voltage', 'max_heading', 'approximate');
  assert.match(note, /heading ψ\(t\) is the same in every model \(45\) for the same voltages \(the motor law is linear\)/);
  assert.doesNotMatch(note, /battery/);
  await zeroClaimFits(page, note);
  note = await smallDriveMap(page, 'voltage', 'final_position', 'approximate_nonholonomic');
  assert.match(note, /non-holonomic variant keeps the exact body path \(55\)–\(58\) for the same voltages \(the motor law is linear\)/);
  assert.doesNotMatch(note, /for any torques/);
  // command mode: only while no controller is clamped at the battery voltage
  await page.click('#tab-compare');
  note = await smallDriveMap(page, 'command', 'max_heading', 'approximate');
  assert.match(note, /while no wheel's voltage is at the battery limit/);
  await zeroClaimFits(page, note);
  await page.click('#tab-compare');
  note = await smallDriveMap(page, 'command', 'max_position', 'approximate_nonholonomic');
  assert.match(note, /exact body path \(55\)–\(58\) for the same commanded velocity, while no wheel's voltage is at the battery limit/);
  await zeroClaimFits(page, note);
  assert.deepEqual(problems, []);
  await context.close();
});

const mapPaths = (page) => page.$$eval('#map-path-0 option', (os) => os.map((o) => o.value));

test('the map\'s parameter list follows the Drive, profile type and knots while the map shows', async () => {
  const { page, context, problems } = await openPage();
  await waitDone(page);
  await page.selectOption('#torque-type', 'constant');
  await openMapTab(page);
  assert.ok((await mapPaths(page)).includes('/torques/values/1'), 'torques offered with a torque drive');
  // the Drive switched while the map shows: drive pointers, no torque ones
  await page.selectOption('#drive-kind', 'voltage');
  let paths = await mapPaths(page);
  assert.ok(paths.includes('/drive/voltage/values/0') && paths.includes('/drive/motor/stall_torque'), paths.join(' '));
  assert.deepEqual(paths.filter((p) => p.startsWith('/torques/')), []);
  assert.ok(!(await page.inputValue('#map-path-0')).startsWith('/torques/'), 'the chosen parameter is not a stale torque one');
  // a profile type: knots of the voltage profile, and their count as rows come and go
  await page.selectOption('#voltage-type', 'piecewise_linear');
  paths = await mapPaths(page);
  assert.ok(paths.includes('/drive/voltage/t/1') && !paths.includes('/drive/voltage/t/2'), paths.join(' '));
  await page.click('#voltage-editor button:text("Add voltage knot")');
  assert.ok((await mapPaths(page)).includes('/drive/voltage/values/2/3'));
  await page.click('#voltage-editor button[aria-label="remove voltage knot 3"]');
  await page.click('#voltage-editor button[aria-label="remove voltage knot 2"]');
  paths = await mapPaths(page);
  assert.ok(paths.includes('/drive/voltage/t/0') && !paths.includes('/drive/voltage/t/1'), paths.join(' '));
  // command mode: the twist and the controller
  await page.selectOption('#drive-kind', 'command');
  paths = await mapPaths(page);
  assert.ok(paths.includes('/drive/command/twist/values/0') && paths.includes('/drive/command/controller/kp'), paths.join(' '));
  assert.deepEqual(paths.filter((p) => p.startsWith('/drive/voltage/')), []);
  // and back to torques, a sine profile
  await page.selectOption('#drive-kind', 'torques');
  await page.selectOption('#torque-type', 'sine');
  paths = await mapPaths(page);
  assert.ok(paths.includes('/torques/amplitude/3') && !paths.some((p) => p.startsWith('/drive/')), paths.join(' '));
  assert.deepEqual(problems, []);
  await context.close();
});

// A download's name and text, started by clicking `selector`.
async function downloaded(page, selector) {
  const [d] = await Promise.all([page.waitForEvent('download'), page.click(selector)]);
  const chunks = [];
  for await (const c of await d.createReadStream()) chunks.push(c);
  return { name: d.suggestedFilename(), text: Buffer.concat(chunks).toString('utf8') };
}
const csvRequest = (text) => JSON.parse(/^# request: (.*)$/m.exec(text)[1]);

test('after a failed run, the CSV and JSON exports still describe the run the plots show', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  await page.click('#presets button[data-preset="figure4"]');
  await waitDone(page);
  const jsonBefore = await downloaded(page, '#download-json');
  const csvBefore = await downloaded(page, '#download-csv');
  const shown = JSON.parse(jsonBefore.text);
  assert.equal(shown.request.t_end, Number(await page.inputValue('[data-field="t_end"]')), 'the JSON export is the run just made');
  assert.deepEqual(csvRequest(csvBefore.text), shown.request);
  // a run the server refuses (a negative t_end): the old plots stay, dimmed
  await setField(page, 't_end', -1);
  await page.click('#run');
  await page.waitForFunction(() => document.getElementById('status').classList.contains('error') ||
    /refused/.test(document.getElementById('status').textContent), null, { timeout: 30000 });
  assert.match(await page.textContent('#status'), /refused/);
  const failed = await page.evaluate(() => window.mecanumApp.request);
  assert.equal(failed.t_end, -1, 'the failed request is the form\'s');
  const jsonAfter = await downloaded(page, '#download-json');
  const doc = JSON.parse(jsonAfter.text);
  assert.deepEqual(doc.request, shown.request, 'JSON: the request of the response shown');
  assert.equal(doc.link, shown.link, 'JSON: the link of the run shown');
  assert.deepEqual(doc.response, shown.response);
  // the CSV is the shown request re-run as CSV (the failed one would be refused: no download)
  const csvAfter = await downloaded(page, '#download-csv');
  assert.deepEqual(csvRequest(csvAfter.text), shown.request, 'CSV header: the request of the response shown');
  assert.doesNotMatch(csvAfter.text.split('\n').filter((l) => l.startsWith('#')).join('\n'), /"t_end":-1/);
  assert.equal(jsonAfter.name, jsonBefore.name, 'file name: the shown run\'s preset and t_end');
  await context.close();
});

test('server errors naming a drive\'s parts or whole profiles read in the student\'s words', async () => {
  const { page, context } = await openPage();
  await waitDone(page);
  await page.selectOption('#drive-kind', 'command');
  let reply = null;
  await page.route(/\/api\/v1\/(compare|simulate)$/, (route) => route.fulfill({ status: 422, contentType: 'application/json',
    body: JSON.stringify({ error: { code: 'invalid_value', field: reply, message: `${reply} is not valid` } }) }));
  // path -> words the message must say instead (the profile's and the part's names from the form)
  const cases = {
    'drive.command.controller': /the speed controller/,
    'drive.command.twist.type': /the type of the commanded velocity/,
    'drive.command.twist.t': /the command knot times of the commanded velocity/,
    'drive.voltage.t': /the voltage knot times of the voltage profile/,
    'drive.voltage.values': /the values of the voltage profile/,
    'drive.voltage.amplitude': /the amplitudes of the voltage profile/,
    'drive.voltage.type': /the type of the voltage profile/,
    'torques.values': /the values of the wheel torques/,
    'drive.command': /the commanded velocity with speed control/,
    friction: /the grip check/,
    drive: /the motors \(Drive\) is not valid/,
  };
  for (const [path, words] of Object.entries(cases)) {
    reply = path;
    await page.evaluate(() => { document.getElementById('status').textContent = ''; });
    await page.click('#run');
    await page.waitForFunction(() => /refused/.test(document.getElementById('status').textContent), null, { timeout: 30000 });
    const status = await page.textContent('#status');
    assert.match(status, words, `${path}: ${status}`);
    assert.ok(!status.includes(path + ' ') && !status.includes(`field ${path})`), `${path} not shown raw: ${status}`);
  }
  await context.close();
});
