// mecanum-sim explorer: live mode's panel (issue 25): sliders for the four
// torques (or voltages, or the commanded twist, by the form's drive) and
// J1, J2, m1, which edit the scenario the form holds.  While one moves, the
// plots follow (live.js); on release (the slider's change event, and no
// input for RELEASE_MS: a held arrow key is one drag; or a pointer or key let
// go, as a drag back to its start fires no change) its value goes into the
// form and a normal Run draws the scenario at its own samples, with the
// notes, and puts it in the URL.  The panel sticks to the top of the
// results, so the plots stay in view under a finger.
import { $, fieldEl } from './dom.js';
import { app } from './state.js';
import { ROBOT } from './models.js';
import { PROFILES } from './profiles.js';
import { driveKind } from './drive.js';
import { readRequest } from './form.js';
import { compactRequest } from './scenario.js';
import { inputProblems } from './form_numbers.js';
import { humanField, humanMessage } from './field_names.js';
import { setStatus } from './status.js';
import { showFieldError } from './field_errors.js';
import { runScenario } from './compare.js';
import { liveInput, liveRelease, liveHeaders, setLiveHooks, LIVE_SAMPLES } from './live.js';

const RELEASE_MS = 250;

// Each slider's range [lo, hi] and step, by the profile it edits; a value
// outside the range widens it.
const PROFILE_RANGE = {
  torques: () => [-0.5, 0.5, 0.005],
  'drive.voltage': () => [-12, 12, 0.1],
  'drive.command.twist': (i) => (i < 2 ? [-3, 3, 0.02] : [-6, 6, 0.05]),
};
const ROBOT_RANGE = { J1: [1e-4, 2.5e-3, 1e-5], J2: [5e-5, 1.25e-3, 5e-6], m1: [0.05, 1.5, 0.01] };

// The sliders the form's scenario has: {field, label, unit, lo, hi, step}.
function sliderSpecs() {
  const kind = driveKind();
  const spec = PROFILES[{ torques: 'torques', voltage: 'drive.voltage', command: 'drive.command.twist' }[kind]];
  const constant = $(spec.select).value === 'constant';
  const out = [];
  if (constant) spec.columns.forEach((c, i) => out.push({ field: `${spec.prefix}.values[${i}]`, label: c.label, unit: c.unit, range: PROFILE_RANGE[spec.prefix](i) }));
  for (const [k, unit, , help] of ROBOT) if (ROBOT_RANGE[k]) out.push({ field: `robot.${k}`, label: k, help, unit, range: ROBOT_RANGE[k] });
  return { out, constant, spec };
}

// Sets `field` ("torques.values[2]", "robot.J1") of a request to v.
function setField(req, field, v) {
  const keys = field.replace(/\[(\d+)\]/g, '.$1').split('.');
  let o = req;
  for (const k of keys.slice(0, -1)) o = o[k] || (o[k] = {});
  o[keys[keys.length - 1]] = v;
}

const fmt = (v, unit) => `${+v.toPrecision(4)}${unit ? ` ${unit}` : ''}`;
// the slider's number: its value string read without the float noise of min + k step
const sliderValue = (input) => +Number(input.value).toPrecision(10);

// A slider set to the form's value, its grid anchored there so that the
// value is on it.
function fillSlider(input, out, s) {
  const v = Number(fieldEl(s.field).value);
  const [lo, hi, step] = s.range, val = Number.isFinite(v) ? v : lo;
  const k = Math.ceil((val - Math.min(lo, val)) / step - 1e-9);
  input.min = String(+(val - k * step).toPrecision(12));
  input.max = String(Math.max(hi, val));
  input.step = String(step);
  input.value = String(val);
  out.textContent = fmt(val, s.unit);
  input.setAttribute('aria-valuetext', out.textContent);
}

function sliderFor(s) {
  const wrap = document.createElement('label');
  wrap.className = 'live-slider';
  const name = document.createElement('span'), out = document.createElement('output'), input = document.createElement('input');
  name.textContent = s.label;
  if (s.help) wrap.title = s.help;
  input.type = 'range';
  input.dataset.liveField = s.field;
  fillSlider(input, out, s);
  input.addEventListener('input', (e) => moved(input, s, out, e.timeStamp));
  input.addEventListener('change', () => scheduleRelease());
  wrap.append(name, ' ', out, input);
  return wrap;
}

// The drag in progress: the request it edits (the form's, when it began).
let drag = null, releaseTimer = null;

function beginDrag() {
  if (!app.response) { // a drag redraws plots a run has drawn (and Plotly, loaded for it)
    setStatus('Live mode starts from a run shown: press Run first.', 'error');
    return null;
  }
  inputProblems.clear();
  const full = readRequest();
  if (inputProblems.size || !full.models.length) {
    const [el, why] = [...inputProblems.entries()][0] || [null, 'choose at least one model'];
    setStatus(`Live mode needs a scenario the form can run: ${el && el.dataset.field ? humanField(el.dataset.field) : 'the models'} — ${why}.`, 'error');
    return null;
  }
  $('results').classList.add('live-dragging');
  return { req: compactRequest(full), moved: new Set() };
}

function moved(input, s, out, inputAt) {
  clearTimeout(releaseTimer);
  if (!drag) drag = beginDrag();
  if (!drag) return;
  const v = sliderValue(input);
  out.textContent = fmt(v, s.unit);
  input.setAttribute('aria-valuetext', out.textContent);
  setField(drag.req, s.field, v);
  drag.moved.add(input);
  if (!drag.said) { say(`Updating… (${Math.min(drag.req.samples, LIVE_SAMPLES)} samples while you drag)`, 'busy'); drag.said = true; }
  liveInput({ req: structuredClone(drag.req), inputAt, field: s.field, value: v, label: s.label, unit: s.unit });
}

function scheduleRelease() {
  clearTimeout(releaseTimer);
  releaseTimer = setTimeout(release, RELEASE_MS);
}

// The drag's values go into the form, and a normal Run of it draws everything.
async function release() {
  if (!drag) return;
  const done = drag;
  drag = null;
  liveRelease();
  for (const input of done.moved) fieldEl(input.dataset.liveField).value = String(sliderValue(input));
  say(`Running the full scenario (${done.req.samples} samples)…`, 'busy');
  await runScenario({ headers: liveHeaders() });
  if (drag) return; // a new drag began meanwhile: it draws, and releases in turn
  $('results').classList.remove('live-dragging');
  document.querySelectorAll('#results .live-behind').forEach((f) => f.classList.remove('live-behind'));
  const shown = app.shownRequest && app.response;
  say(shown && $('results').classList.contains('stale') ? 'The full run failed: see the message above the plots and at the Run button.'
    : shown ? `Shown: the full run, ${Object.values(app.response.runs)[0].series.t.length} samples, notes included.` : '', '');
}

// The line says what happens; while dragging it changes 25 times a second,
// so it is announced only when it settles (aria-live off until then).
function say(text, kind, settled = kind !== 'busy') {
  const l = $('live-line');
  l.setAttribute('aria-live', settled ? 'polite' : 'off');
  l.textContent = text;
  l.className = `live-line ${kind || ''}`;
}

// The line under the sliders says what the drawn drag run is, from its request.
function drawn(entry, result) {
  const t = Object.values(result.runs)[0].series.t;
  const parts = entry.field.replace(/\[(\d+)\]/g, '.$1').split('.');
  const v = parts.reduce((o, k) => o[k], entry.body);
  say(`Updating… shown: ${entry.label} = ${fmt(v, entry.unit)} (${t.length} samples); notes when you let go.`, 'busy');
}

function failed(e, status) {
  const msg = humanMessage(e);
  const text = e.code === 'connection' ? 'The connection to the server was lost: no answer arrived.'
    : `${status === 503 ? 'Server busy' : 'The server refused the scenario'}: ${msg}${e.field ? ` (field ${humanField(e.field)})` : ''}`;
  say(`Not updated: ${text}`, 'error');
  setStatus(text, 'error');
  if (e.field) showFieldError(e.field, msg);
}

// The sliders of the form's scenario, read again (after a run, an edit).
function refresh() {
  if (drag || $('live-body').hidden) return;
  const { out, constant, spec } = sliderSpecs();
  const now = [...document.querySelectorAll('#live-sliders input')];
  // the same sliders are set again in place: a keyboard's focus stays
  if (now.map((i) => i.dataset.liveField).join() === out.map((s) => s.field).join()) {
    now.forEach((input, k) => fillSlider(input, input.previousElementSibling, out[k]));
  } else {
    $('live-sliders').replaceChildren(...out.map(sliderFor));
  }
  $('live-profile-note').textContent = constant ? '' : `The ${spec.columns.map((c) => c.head.split(' ')[0]).join(', ')} sliders need a constant profile: this scenario's is ${$(spec.select).value.replace('_', ' ')} (edit it in the form).`;
}

function toggle() {
  const open = $('live-body').hidden;
  $('live-body').hidden = !open;
  $('live').classList.toggle('open', open);
  $('live-toggle').setAttribute('aria-expanded', String(open));
  $('live-toggle').textContent = open ? 'Close live mode' : 'Live: drag to explore';
  if (open) refresh();
}

export function initLivePanel() {
  const panel = document.createElement('section');
  panel.id = 'live'; panel.className = 'live'; panel.setAttribute('aria-label', 'Live mode');
  panel.innerHTML = '<button type="button" id="live-toggle" aria-expanded="false" aria-controls="live-body">Live: drag to explore</button>' +
    '<div id="live-body" hidden><p class="hint">Drag a slider (or use the arrow keys): the plots on screen follow at once, at ' +
    `${LIVE_SAMPLES} samples; when you let go, the scenario runs at its own samples and every plot and note is redrawn. ` +
    'While you drag, only the plots on screen are redrawn, without their legends; the others are dimmed until you let go.</p>' +
    '<p class="hint" id="live-profile-note"></p><div id="live-sliders" class="live-sliders"></div>' +
    '<p id="live-line" class="live-line" aria-live="polite"></p></div>';
  $('results').insertBefore(panel, $('stale-note'));
  $('live-toggle').addEventListener('click', toggle);
  $('scenario').addEventListener('change', refresh);
  $('results').addEventListener('run-shown', refresh);
  setLiveHooks({ drawn, failed });
  // a drag that ends where it began fires no change event: the finger or
  // button let go (anywhere), or a key let go, ends it too
  for (const ev of ['pointerup', 'pointercancel', 'keyup']) window.addEventListener(ev, () => { if (drag) scheduleRelease(); });
}
