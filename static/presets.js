// mecanum-sim explorer: the server's presets, as buttons that open them in
// the comparison, with their claims in words.
import { $ } from './dom.js';
import { app } from './state.js';
import { LABEL } from './models.js';
import { fillForm } from './form.js';
import { setStatus } from './status.js';
import { runScenario } from './compare.js';

// Files the server skipped, so that the teacher who wrote them sees why.
function showSkipped(skipped) {
  $('presets-skipped').textContent = skipped.length
    ? `Scenario files not listed: ${skipped.map((s) => `${s.file} (${s.error})`).join('; ')}.` : '';
}

const QUANTITY_TEXT = { position: 'path of the centre of mass', heading: 'heading ψ', wheels: 'each wheel\'s speed' };

// A preset's claims, in words: what the student should see in the plots.
export function showClaims(claims) {
  const ul = $('preset-claims');
  ul.textContent = '';
  for (const c of claims) {
    const li = document.createElement('li');
    li.textContent = `${LABEL[c.model] || c.model}: ${QUANTITY_TEXT[c.quantity] || c.quantity} ${c.is} with exact` +
      (c.until !== undefined ? ` until t = ${c.until} s` : '');
    ul.appendChild(li);
  }
}

// On a narrow screen the results are far below the presets: a tap says it
// runs right there, and brings the first result into view when it is done.
const narrow = () => window.matchMedia('(max-width: 800px)').matches;

async function tapPreset(p, button) {
  const line = $('preset-progress');
  line.textContent = narrow() ? `Running “${p.title}”… the results appear below.` : '';
  // the list of presets is taller than a phone's screen: the line under it
  // is brought to the middle of the screen, so the tap is answered in view
  if (narrow()) line.scrollIntoView({ block: 'center' });
  await selectPreset(p, button);
  line.textContent = '';
  if (narrow() && app.shownPresetId === p.id) $('robot-view').closest('figure').scrollIntoView({ block: 'start' });
}

export function selectPreset(p, button) {
  app.presetId = p.id;
  document.querySelectorAll('#presets button').forEach((b) => b.setAttribute('aria-pressed', String(b === button)));
  $('preset-description').textContent = p.description;
  showClaims(p.claims || []);
  fillForm(p.request);
  app.index = 0;
  return runScenario();
}

// Fetches the presets and makes a button for each.
export async function loadPresets() {
  try {
    const resp = await fetch('/api/v1/presets');
    const doc = await resp.json();
    app.presets = doc.presets || [];
    showSkipped(doc.skipped || []);
  } catch (e) {
    setStatus(`Cannot load the presets: ${e.message}`, 'error');
  }
  for (const p of app.presets) {
    const b = document.createElement('button');
    b.type = 'button'; b.textContent = p.title; b.dataset.preset = p.id; b.setAttribute('aria-pressed', 'false');
    b.addEventListener('click', () => tapPreset(p, b));
    $('presets').appendChild(b);
  }
}
