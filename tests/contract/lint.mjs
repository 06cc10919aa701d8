// Lints api/openapi.json with Spectral (spectral.yaml: spectral:oas) and
// Redocly (redocly.yaml: recommended), and fails on any error or warning
// either reports, or on an error code the server's source sends that the
// document does not list (auditCodes, below).
//
// --self-test: each tool must name both defects seeded into a copy of the
// document (an operation without operationId; a $ref to a schema that does
// not exist), and the audit must notice a code taken out, so the lint
// cannot pass vacuously.
//
// Usage: node lint.mjs SOURCE_ROOT [--self-test]
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = process.argv[2];
if (!root) {
  console.error('usage: node lint.mjs SOURCE_ROOT [--self-test]');
  process.exit(2);
}
const bin = (name) => join(here, 'node_modules', '.bin', name);

// Runs a tool that exits non-zero on problems; returns its stdout either way.
function run(cmd, args) {
  try {
    return execFileSync(cmd, args, { cwd: here, encoding: 'utf8', stdio: ['ignore', 'pipe', 'pipe'], maxBuffer: 64 << 20 });
  } catch (e) {
    if (typeof e.stdout === 'string' && e.stdout.trim()) return e.stdout;
    throw new Error(`${cmd} failed without a report: ${e.stderr || e.message}`);
  }
}

// Problems as "tool: severity path: message".
function spectral(file) {
  const out = JSON.parse(run(bin('spectral'), ['lint', '--ruleset', join(here, 'spectral.yaml'), '--format', 'json', '--quiet', file]) || '[]');
  const sev = ['error', 'warning', 'info', 'hint'];
  return out.map((p) => `spectral: ${sev[p.severity]} ${p.code} at ${p.path.join('.')}: ${p.message}`);
}
function redocly(file) {
  const out = JSON.parse(run(bin('redocly'), ['lint', '--config', join(here, 'redocly.yaml'), '--format', 'json', file]));
  return out.problems.map((p) => `redocly: ${p.severity} ${p.ruleId} at ${p.location?.[0]?.pointer ?? ''}: ${p.message}`);
}

// Every (status, code) pair the server's source sends as a literal
// (api_error_set, send_error, the sweep decoder's helpers, refuse_full's
// codes, the framing check's 501) must be in the document: the code in the
// error schema of that status (Error400, ...), or, for a failed job's own
// error (point_lost, ...), in Job.error's code enum.  So a code or status
// added to the server without the document fails here, exercised or not.
function sourcePairs() {
  const files = execFileSync('find', ['api', 'server', '-name', '*.c'], { cwd: root, encoding: 'utf8' }).split('\n').filter(Boolean);
  const pairs = new Map(); // "status code" -> first file:line
  const add = (st, code, where) => { const k = `${st} ${code}`; if (!pairs.has(k)) pairs.set(k, where); };
  for (const f of files) {
    const text = readFileSync(join(root, f), 'utf8');
    const at = (i) => `${f}:${text.slice(0, i).split('\n').length}`;
    for (const m of text.matchAll(/\b(?:api_error_set|send_error)\(\s*[^,()]+,\s*(\d{3}),\s*"([a-z_]+)"/g)) add(m[1], m[2], at(m.index));
    for (const m of text.matchAll(/\b(?:param_fail\([^,]+,[^,]+|fail\(err),\s*"([a-z_]+)"/g)) add('422', m[1], at(m.index)); // api/sweep.c: 422
    if (f.endsWith('submit.c')) for (const m of text.matchAll(/\bcode = "([a-z_]+)"/g)) add('503', m[1], at(m.index)); // refuse_full
    for (const m of text.matchAll(/status == (\d{3}) \? "([a-z_]+)" : "([a-z_]+)"/g)) { add(m[1], m[2], at(m.index)); add('400', m[3], at(m.index)); }
  }
  return pairs;
}
function auditCodes(d) {
  const jobCodes = d.components.schemas.Job.properties.error?.properties?.code?.enum ?? [];
  const problems = [];
  const pairs = sourcePairs();
  if (pairs.size < 20) problems.push(`audit: only ${pairs.size} (status, code) pairs found in the source; the patterns no longer match it`);
  for (const [k, where] of pairs) {
    const [st, code] = k.split(' ');
    const schema = d.components.schemas[`Error${st}`];
    const codes = schema?.allOf?.[1]?.properties?.error?.properties?.code?.enum ?? [];
    // 405 answers a method the path does not take, which is no operation's: info.description says it
    const inInfo = st === '405' && d.info.description.includes(`405 ${code}`);
    if (!codes.includes(code) && !jobCodes.includes(code) && !inInfo)
      problems.push(`audit: ${where} sends ${st} ${code}, which api/openapi.json does not list (components.schemas.Error${st}, or Job.error.code)`);
  }
  return { problems, count: pairs.size };
}

const doc = join(root, 'api', 'openapi.json');
if (!process.argv.includes('--self-test')) {
  const audit = auditCodes(JSON.parse(readFileSync(doc, 'utf8')));
  const problems = [...spectral(doc), ...redocly(doc), ...audit.problems];
  console.log(`audit: ${audit.count} (status, code) pairs in the server's source`);
  for (const p of problems) console.error(p);
  console.log(`lint: Spectral, Redocly and the source audit report ${problems.length} problems in api/openapi.json`);
  process.exit(problems.length ? 1 : 0);
}

// Both defects in one copy (one run per tool): each tool must name each.
const tmp = mkdtempSync(join(tmpdir(), 'mecanum-lint-'));
const d = JSON.parse(readFileSync(doc, 'utf8'));
delete d.paths['/api/v1/simulate'].post.operationId;
d.paths['/api/v1/models'].get.responses['200'].content['application/json'].schema = { $ref: '#/components/schemas/NoSuchSchema' };
const file = join(tmp, 'seeded.json');
writeFileSync(file, JSON.stringify(d, null, 2));
const seeds = [['no operationId', /operation-operationId at .*simulate/], ['a $ref to a missing schema', /(invalid-ref|no-unresolved-refs) at .*models/]];
let bad = 0;
for (const [tool, lint] of [['spectral', spectral], ['redocly', redocly]]) {
  const problems = lint(file);
  for (const [name, re] of seeds) {
    const found = problems.find((p) => re.test(p.replace(/~1/g, '/')));
    console.log(`self-test: ${tool} on a document with ${name}: ${found ?? 'NOT FOUND'}`);
    if (!found) bad++;
  }
}
// and the audit must miss a code taken out of its status's enum
const e503 = d.components.schemas.Error503.allOf[1].properties.error.properties.code;
e503.enum = e503.enum.filter((c) => c !== 'too_many_sweeps');
const missed = auditCodes(d).problems.find((p) => p.includes('503 too_many_sweeps'));
console.log(`self-test: the audit on a document without 503 too_many_sweeps: ${missed ?? 'NOT FOUND'}`);
if (!missed) bad++;
rmSync(tmp, { recursive: true, force: true });
process.exit(bad ? 1 : 0);
