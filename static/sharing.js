// mecanum-sim explorer: the shown run as a CSV or JSON file, and the
// form's scenario as a link.
import { $ } from './dom.js';
import { app } from './state.js';
import { readRequest } from './form.js';
import { compactRequest, toJSON, encodeScenario } from './scenario.js';
import { post, errorOf, endpointFor } from './api.js';
import { humanMessage } from './field_names.js';
import { setStatus } from './status.js';
import { download } from './download.js';
import { exportName, apiVersion, csvHeader } from './provenance.js';

async function downloadCsv() {
  if (!app.shownRequest || !app.response) { setStatus('Run a scenario first.', 'error'); return; }
  const [path, body] = endpointFor(app.shownRequest);
  const resp = await post(`${path}?format=csv`, toJSON(body), 'text/csv');
  if (!resp.ok) { setStatus(`CSV export failed: ${humanMessage(await errorOf(resp))}`, 'error'); return; }
  download(exportName('csv'), new Blob([await csvHeader(), await resp.text()], { type: 'text/csv' }));
}

async function downloadJson() {
  if (!app.response) { setStatus('Run a scenario first.', 'error'); return; }
  const doc = { generator: await apiVersion(), link: app.shownLink, request: app.shownRequest, response: app.response };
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
