// mecanum-sim explorer: shared links to a scenario (#scenario=...): read,
// checked for fields this page does not know, and run in the comparison.
import { $ } from './dom.js';
import { app } from './state.js';
import { ROBOT, INITIAL } from './models.js';
import { fillForm } from './form.js';
import { decodeScenario } from './scenario.js';
import { DRIVE_LINK_FIELDS } from './drive.js';
import { runScenario } from './compare.js';

// The fields a link may carry, as the API's request has them.
// (The profiles' own fields are checked by the server, which names them.)
const LINK_FIELDS = {
  '': ['models', 'model', 'robot', 'initial', 'torques', 'drive', 'friction', 't_end', 'samples', 'solver'],
  robot: ROBOT.map(([k]) => k), initial: INITIAL.map(([k]) => k), solver: ['rtol', 'atol', 'method', 'max_steps'],
  ...DRIVE_LINK_FIELDS,
};
function unknownLinkFields(req) {
  if (!req || typeof req !== 'object' || Array.isArray(req)) return ['(the link is not a scenario)'];
  const out = [];
  const walk = (obj, path) => {
    for (const k of Object.keys(obj)) {
      const sub = path ? `${path}.${k}` : k;
      if (!LINK_FIELDS[path].includes(k)) out.push(sub);
      else if (LINK_FIELDS[sub] && obj[k] && typeof obj[k] === 'object' && !Array.isArray(obj[k])) walk(obj[k], sub);
    }
  };
  walk(req, '');
  return out;
}

// A note about the link itself, kept until another link is opened: runs
// and presets write #status, not this.
export function linkNote(text) {
  $('link-note').textContent = text;
}

// Opens the #scenario=... in the URL; false when there is none.
export async function openScenarioLink() {
  const m = /^#scenario=([A-Za-z0-9_-]*)$/.exec(location.hash);
  if (!m) {
    if (location.hash.startsWith('#scenario=')) linkNote('This link is broken: its scenario has characters a shared link never contains. Check that it was copied whole.');
    return location.hash.startsWith('#scenario=');
  }
  let req;
  try {
    req = decodeScenario(m[1]);
  } catch {
    // the decoder's own words (JSON positions, inflate errors) mean nothing to a student
    linkNote('This link is broken: part of it is missing or changed, so its scenario cannot be read. Copy the whole link again, or ask for it again.');
    return true;
  }
  const unknown = unknownLinkFields(req);
  if (unknown.length) {
    linkNote(`This link has fields this page does not know, so it does not run it: ${unknown.join(', ')}.`);
    return true;
  }
  if (!req.torques && !req.drive) {
    linkNote('This link is broken: its scenario has neither torques nor a drive.');
    return true;
  }
  document.querySelectorAll('#presets button').forEach((b) => b.setAttribute('aria-pressed', 'false'));
  app.presetId = null;
  fillForm(req);
  await runScenario();
  return true;
}
