// mecanum-sim explorer: scenario files, the same shape as the server's
// presets/ folder (api/catalog.h): a teacher downloads a scenario, writes
// its description and claims, and drops it in the folder; a student opens
// one with "Open scenario file".
import { $ } from './dom.js';
import { app } from './state.js';
import { readRequest, fillForm } from './form.js';
import { compactRequest } from './scenario.js';
import { setStatus } from './status.js';
import { download } from './download.js';
import { showClaims } from './presets.js';
import { runScenario } from './compare.js';

function scenarioFile() {
  const preset = app.presets.find((p) => p.id === app.presetId);
  const req = compactRequest(readRequest());
  return {
    id: preset ? preset.id : 'my-scenario',
    title: preset ? preset.title : 'My scenario',
    description: preset ? preset.description : 'What this scenario shows, in your own words.',
    request: req,
    claims: preset ? preset.claims : [],
  };
}

function downloadScenario() {
  const f = scenarioFile();
  download(`scenario-${f.id}.json`, new Blob([`${JSON.stringify(f, null, 2)}\n`], { type: 'application/json' }));
}

async function openScenarioFile(file) {
  let doc;
  try {
    doc = JSON.parse(await file.text());
  } catch (e) {
    setStatus(`${file.name} is not a scenario file: it is not valid JSON (${e.message}).`, 'error');
    return;
  }
  const req = doc && typeof doc === 'object' && doc.request ? doc.request : doc;
  if (!req || typeof req !== 'object' || !(req.torques || req.drive)) {
    setStatus(`${file.name} is not a scenario file: it has no "request" with "torques" or "drive".`, 'error');
    return;
  }
  app.presetId = null;
  document.querySelectorAll('#presets button').forEach((b) => b.setAttribute('aria-pressed', 'false'));
  $('preset-description').textContent = doc.request ? `${doc.title || file.name}: ${doc.description || ''}` : file.name;
  showClaims(Array.isArray(doc.claims) ? doc.claims : []);
  fillForm(req);
  app.index = 0;
  await runScenario();
}

export function initScenarioFiles() {
  $('download-scenario').addEventListener('click', downloadScenario);
  $('open-scenario').addEventListener('change', (e) => {
    const f = e.target.files && e.target.files[0];
    if (f) openScenarioFile(f).finally(() => { e.target.value = ''; });
  });
}
