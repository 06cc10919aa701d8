// mecanum-sim explorer: "Copy as curl" and "Copy as Python" for the run the
// plots show: the path and the exact body the page sent for it
// (app.shownSent, set by compare.js), as a shell command, or as a script for
// the Python client (clients/python, docs/client.md) with the same values.
// The text is also shown, selected, for browsers without a clipboard (a
// page served over plain http from another machine has none).
import { $ } from './dom.js';
import { app } from './state.js';
import { setStatus } from './status.js';

// POSIX shell single quotes: nothing inside is special but ' itself
const shellQuote = (s) => `'${s.replace(/'/g, "'\\''")}'`;

export function curlCommand(origin, path, body) {
  return `curl -s -H 'Content-Type: application/json' --data-binary ${shellQuote(body)} ${shellQuote(origin + path)}`;
}

// A JSON value as a Python literal with the same value: numbers in
// JavaScript's shortest round-trip digits (Python reads them back to the same
// double), strings in JSON's escapes (valid in Python too).
export function pythonLiteral(v, indent = '') {
  if (v === null) return 'None';
  if (v === true) return 'True';
  if (v === false) return 'False';
  if (typeof v === 'number' || typeof v === 'string') return JSON.stringify(v);
  const inner = `${indent}    `;
  if (Array.isArray(v)) {
    const items = v.map((x) => pythonLiteral(x, inner));
    const flat = `[${items.join(', ')}]`;
    return flat.length <= 72 && !flat.includes('\n') ? flat : `[\n${items.map((x) => inner + x).join(',\n')},\n${indent}]`;
  }
  const entries = Object.entries(v).map(([k, x]) => `${inner}${JSON.stringify(k)}: ${pythonLiteral(x, inner)}`);
  return entries.length ? `{\n${entries.join(',\n')},\n${indent}}` : '{}';
}

export function pythonScript(origin, path, body) {
  const call = path.replace(/^\/api\/v1\//, '');
  return [
    `# The run the mecanum-sim page showed: POST ${path}.`,
    '# The client is clients/python in the repository (docs/client.md).',
    'from mecanum_sim import Client',
    '',
    `client = Client(${JSON.stringify(origin)})`,
    `request = ${pythonLiteral(JSON.parse(body))}`,
    `result = client.${call}(request)`,
    '',
  ].join('\n');
}

async function copy(kind) {
  const sent = app.shownSent;
  if (!sent || !app.response) { setStatus('Run a scenario first.', 'error'); return; }
  const text = kind === 'curl' ? curlCommand(location.origin, sent.path, sent.body) : pythonScript(location.origin, sent.path, sent.body);
  const box = $('copy-text');
  box.value = text;
  box.hidden = false;
  box.rows = Math.min(text.split('\n').length + 1, 16);
  const what = `${kind === 'curl' ? 'A curl command' : 'A Python script'} for the run shown (POST ${sent.path})`;
  try {
    await navigator.clipboard.writeText(text);
    setStatus(`${what} is copied, and below.`);
  } catch {
    box.select();
    setStatus(`${what} is below: copy it from the box.`);
  }
}

// A new run replaces the one the box was for.
export function clearCopied() {
  $('copy-text').hidden = true;
  $('copy-text').value = '';
}

export function initCopyRequest() {
  $('copy-curl').addEventListener('click', () => copy('curl'));
  $('copy-python').addEventListener('click', () => copy('python'));
}
