// Lints api/openapi.json with Spectral (spectral.yaml: spectral:oas) and
// Redocly (redocly.yaml: recommended), and fails on any error or warning
// either reports.
//
// --self-test: each tool must name both defects seeded into a copy of the
// document (an operation without operationId; a $ref to a schema that does
// not exist), so the lint cannot pass vacuously.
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

const doc = join(root, 'api', 'openapi.json');
if (!process.argv.includes('--self-test')) {
  const problems = [...spectral(doc), ...redocly(doc)];
  for (const p of problems) console.error(p);
  console.log(`lint: Spectral and Redocly report ${problems.length} problems in api/openapi.json`);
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
rmSync(tmp, { recursive: true, force: true });
process.exit(bad ? 1 : 0);
