// mecanum-sim explorer: the shown run as a CSV or JSON file, and the
// form's scenario as a link.
import { $ } from './dom.js';
import { app } from './state.js';
import { readRequest } from './form.js';
import { compactRequest, encodeScenario } from './scenario.js';
import { MODELS } from './models.js';
import { setStatus } from './status.js';
import { download } from './download.js';
import { exportName, apiVersion, csvHeader } from './provenance.js';
import { exactReply } from './output_select.js';

// The unit of each series column (the API's, docs/api.md); mu_required is a ratio.
const UNIT = { t: 's', x: 'm', y: 'm', psi: 'rad', v_xi: 'm/s', v_eta: 'm/s', omega: 'rad/s', kinetic_energy: 'J', work: 'J',
  constraint_residual: 'rad/s', electrical_energy: 'J', copper_loss: 'J', other_loss: 'J', x_cmd: 'm', y_cmd: 'm', psi_cmd: 'rad',
  tracking_error: 'm' };
const unitOf = (c) => UNIT[c] || { w: 'rad/s', M: 'N m', F: 'N', V: 'V', I: 'A', w_ref: 'rad/s', mu_required: '1' }[c.replace(/[1-4]$/, '')] || '';

// The CSV of the run shown, from its exact reply (the one the page holds
// carries only the series the page reads: output_select.js asks again for
// the rest): the server's ?format=csv layout (one row per model and sample,
// the union of the models' columns, empty where a model has none), with a
// "# units:" line before the column names.
export function csvOf(result) {
  const names = MODELS.filter((m) => result.runs[m]);
  const cols = [];
  for (const m of names) for (const c of Object.keys(result.runs[m].series)) if (!cols.includes(c)) cols.push(c);
  const rows = [`# units: ${cols.map((c) => `${c} ${unitOf(c)}`).join(', ')}`, ['model', ...cols].join(',')];
  for (const m of names) {
    const s = result.runs[m].series;
    for (let k = 0; k < s.t.length; k++) rows.push([m, ...cols.map((c) => (c in s ? String(s[c][k]) : ''))].join(','));
  }
  return `${rows.join('\n')}\n`;
}

async function downloadCsv() {
  if (!app.shownRequest || !app.response) { setStatus('Run a scenario first.', 'error'); return; }
  const full = await exactReply(app.shownSent, app.response);
  download(exportName('csv'), new Blob([await csvHeader(), csvOf(full)], { type: 'text/csv' }));
}

async function downloadJson() {
  if (!app.response) { setStatus('Run a scenario first.', 'error'); return; }
  const doc = { generator: await apiVersion(), link: app.shownLink, request: app.shownRequest, response: await exactReply(app.shownSent, app.response) };
  download(exportName('json'), new Blob([JSON.stringify(doc)], { type: 'application/json' }));
}

async function copyLink() {
  const req = compactRequest(readRequest());
  history.replaceState(null, '', `#scenario=${encodeScenario(req)}`);
  try {
    await navigator.clipboard.writeText(location.href);
    setStatus('Link copied: it reproduces this scenario.');
  } catch {
    setStatus(`Copy this link: ${location.href}`);
  }
}

export function initSharing() {
  $('download-csv').addEventListener('click', () => downloadCsv().catch((e) => setStatus(String(e), 'error')));
  $('download-json').addEventListener('click', () => downloadJson().catch((e) => setStatus(String(e), 'error')));
  $('copy-link').addEventListener('click', copyLink);
}
