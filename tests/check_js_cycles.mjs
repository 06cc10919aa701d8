// The page's ES modules (static/*.js): no import cycle, no function over
// MAX_LINES lines (issue 22).  A cycle makes a module's bindings depend on
// evaluation order (a view that reads another's export before that module has
// run sees a TDZ error), and a long function hides what it does.
//
// Usage: node check_js_cycles.mjs [--self-test] STATIC_DIR
//   --self-test first checks the checker on small folders it writes (a cycle,
//   a dynamic-import cycle, a long function, braces in strings, comments,
//   templates and regexes), so that a checker that can no longer fail fails.
// No npm dependencies: node's own fs, os and path.
import { readdirSync, readFileSync, writeFileSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, basename, posix } from 'node:path';
import { pathToFileURL } from 'node:url';

const MAX_LINES = 80;

// ---------- a small lexer: code with strings, comments and regexes blanked ----------

// Characters after which a "/" starts a regex literal, not a division.
const REGEX_AFTER = new Set('(,=:[!&|?{};+-*%<>~^'.split(''));
const REGEX_KEYWORDS = /(?:^|[^\w$])(?:return|typeof|case|do|else|in|of|new|delete|void|throw|yield|await)$/;

// `masked`: the source with the insides of comments, strings, template
// text and regex literals replaced by spaces (newlines kept, so offsets and
// line numbers are the source's); `strings`: each string literal's start
// offset (its quote) -> its text, for the import specifiers.
export function lex(src) {
  const out = src.split('');
  const strings = new Map();
  const blank = (from, to) => { for (let k = from; k < to; k++) if (out[k] !== '\n') out[k] = ' '; };
  const stack = []; // '{' for a block, '${' for a template expression
  let i = 0;
  let last = ''; // the last significant code character, for regex-or-division
  const lastWordEndsKeyword = () => REGEX_KEYWORDS.test(src.slice(Math.max(0, i - 12), i).trimEnd());

  function template() { // from just after a backquote or a "}" that closes ${
    while (i < src.length) {
      const c = src[i];
      if (c === '\\') { blank(i, i + 2); i += 2; continue; }
      if (c === '`') { i++; last = '`'; return; }
      if (c === '$' && src[i + 1] === '{') { stack.push('${'); blank(i, i + 2); i += 2; last = '{'; return; }
      blank(i, i + 1); i++;
    }
  }

  while (i < src.length) {
    const c = src[i], d = src[i + 1];
    if (c === '/' && d === '/') {
      const end = src.indexOf('\n', i);
      const stop = end < 0 ? src.length : end;
      blank(i, stop); i = stop; continue;
    }
    if (c === '/' && d === '*') {
      const end = src.indexOf('*/', i + 2);
      const stop = end < 0 ? src.length : end + 2;
      blank(i, stop); i = stop; continue;
    }
    if (c === '"' || c === "'") {
      const start = i;
      let text = '';
      for (i++; i < src.length && src[i] !== c && src[i] !== '\n'; i++) {
        if (src[i] === '\\') { text += src[i + 1]; i++; } else text += src[i];
      }
      i++;
      strings.set(start, text);
      blank(start + 1, i - 1);
      last = c; continue;
    }
    if (c === '`') { i++; template(); continue; }
    if (c === '/' && (last === '' || REGEX_AFTER.has(last) || lastWordEndsKeyword())) {
      const start = i;
      let inClass = false;
      for (i++; i < src.length && src[i] !== '\n'; i++) {
        if (src[i] === '\\') { i++; continue; }
        if (src[i] === '[') inClass = true;
        else if (src[i] === ']') inClass = false;
        else if (src[i] === '/' && !inClass) break;
      }
      blank(start + 1, i);
      i++;
      while (/[a-z]/i.test(src[i] || '')) i++; // flags
      last = '/'; continue;
    }
    if (c === '{') stack.push('{');
    if (c === '}') {
      if (stack.pop() === '${') { blank(i, i + 1); i++; template(); continue; }
    }
    if (!/\s/.test(c)) last = c;
    i++;
  }
  return { masked: out.join(''), strings };
}

const lineAt = (text, offset) => text.slice(0, offset).split('\n').length;

// The offset of the bracket that closes the one at `open`, in masked code.
function closing(masked, open) {
  const pairs = { '(': ')', '{': '}', '[': ']' };
  const want = [];
  for (let k = open; k < masked.length; k++) {
    const ch = masked[k];
    if (pairs[ch]) want.push(pairs[ch]);
    else if (ch === ')' || ch === '}' || ch === ']') {
      if (want.pop() !== ch) return -1;
      if (!want.length) return k;
    }
  }
  return -1;
}

// ---------- what a module imports, and how long its functions are ----------

// The relative specifiers of import declarations, `export ... from` and
// import() calls whose argument is a string literal.
export function importsOf(src) {
  const { masked, strings } = lex(src);
  const out = [];
  const patterns = [
    /(?:^|[^\w$.])import\s*(?:[\w$*{}\s,]+?\s*from\s*)?(?=['"])/g, // import x from '...', import '...'
    /(?:^|[^\w$.])export\s*(?:\*(?:\s*as\s+[\w$]+)?|\{[^}]*\})\s*from\s*(?=['"])/g,
    /(?:^|[^\w$.])import\s*\(\s*(?=['"])/g,
  ];
  for (const re of patterns) {
    for (const m of masked.matchAll(re)) {
      const spec = strings.get(m.index + m[0].length);
      if (spec !== undefined && (spec.startsWith('./') || spec.startsWith('../'))) out.push(spec);
    }
  }
  return [...new Set(out)];
}

// Named functions: `function name(...) {`, and `name = (...) => {` /
// `name = x => {` / `name = function (...) {` (const, let, var, or a property
// assignment such as app.x = ...).  Each with its first and last line.
export function functionsOf(src) {
  const { masked } = lex(src);
  const found = [];
  const body = (name, start, from) => {
    const open = masked.indexOf('{', from);
    const close = open < 0 ? -1 : closing(masked, open);
    if (close < 0) return;
    const first = lineAt(masked, start), last = lineAt(masked, close);
    found.push({ name, first, last, lines: last - first + 1 });
  };
  // declarations and expressions with a name: the parameters, then the body
  for (const m of masked.matchAll(/(?:^|[^\w$.])(?:async\s+)?function\s*\*?\s*([\w$]+)\s*\(/g)) {
    const paren = m.index + m[0].length - 1;
    const end = closing(masked, paren);
    if (end >= 0 && /^\s*\{/.test(masked.slice(end + 1))) body(m[1], m.index + m[0].indexOf('function'), end + 1);
  }
  for (const m of masked.matchAll(/([\w$.]+)\s*=\s*(?:async\s*)?(\(|[\w$]+\s*=>|function\b\s*\*?\s*\()/g)) {
    const start = m.index;
    let after = m.index + m[0].length;
    if (m[2] === '(' || m[2].endsWith('(')) {
      const end = closing(masked, after - 1);
      if (end < 0) continue;
      after = end + 1;
      if (m[2] === '(') { // an arrow's parameters, or a parenthesised expression
        const arrow = /^\s*=>\s*/.exec(masked.slice(after));
        if (!arrow) continue;
        after += arrow[0].length;
      }
    }
    if (/^\s*\{/.test(masked.slice(after))) body(m[1], start, after);
  }
  return found;
}

// ---------- the folder: graph, cycles, long functions ----------

export function check(dir) {
  const files = readdirSync(dir).filter((f) => f.endsWith('.js')).sort();
  const graph = new Map(), missing = [], long = [];
  let functions = 0, longest = null;
  for (const f of files) {
    const src = readFileSync(join(dir, f), 'utf8');
    const deps = [];
    for (const spec of importsOf(src)) {
      const target = posix.normalize(spec);
      if (target.includes('/')) continue; // outside static/*.js (node_modules, ..)
      if (!files.includes(target)) missing.push(`${f} imports ${spec}, which is not in ${dir}`);
      else deps.push(target);
    }
    graph.set(f, deps);
    for (const fn of functionsOf(src)) {
      functions++;
      if (!longest || fn.lines > longest.lines) longest = { ...fn, file: f };
      if (fn.lines > MAX_LINES) long.push(`${f}:${fn.first}: ${fn.name} is ${fn.lines} lines (at most ${MAX_LINES})`);
    }
  }
  return { files, graph, cycles: cyclesOf(graph), missing, long, functions, longest };
}

// One cycle per back edge of a depth-first search, as "a.js -> b.js -> a.js".
export function cyclesOf(graph) {
  const state = new Map(), path = [], cycles = [];
  const visit = (n) => {
    state.set(n, 'open'); path.push(n);
    for (const d of graph.get(n) || []) {
      if (state.get(d) === 'open') cycles.push([...path.slice(path.indexOf(d)), d].join(' -> '));
      else if (!state.has(d)) visit(d);
    }
    path.pop(); state.set(n, 'done');
  };
  for (const n of graph.keys()) if (!state.has(n)) visit(n);
  return cycles;
}

function report(dir) {
  const r = check(dir);
  for (const c of r.cycles) console.error(`js imports: cycle: ${c}`);
  for (const m of r.missing) console.error(`js imports: ${m}`);
  for (const l of r.long) console.error(`js functions: ${l}`);
  if (r.cycles.length || r.missing.length || r.long.length) return false;
  console.log(`js imports: ${r.files.length} modules, no cycle`);
  const l = r.longest;
  console.log(`js functions: ${r.functions} named, none over ${MAX_LINES} lines` +
    (l ? ` (longest ${l.file}:${l.first} ${l.name}, ${l.lines})` : ''));
  return true;
}

// ---------- self-test ----------

function selfTest() {
  const failures = [];
  const expect = (what, ok) => { if (!ok) failures.push(what); };
  const withFolder = (files, fn) => {
    const dir = mkdtempSync(join(tmpdir(), 'js-modules-'));
    try {
      for (const [name, text] of Object.entries(files)) writeFileSync(join(dir, name), text);
      return fn(check(dir));
    } finally {
      rmSync(dir, { recursive: true });
    }
  };
  const fn = (name, lines, inner = '') => `function ${name}() {\n${inner}${'  x();\n'.repeat(lines - 2 - inner.split('\n').length + 1)}}\n`;

  withFolder({ 'a.js': "import { b } from './b.js';\nexport const a = 1;\n", 'b.js': "import { a } from './a.js';\nexport const b = 2;\n" },
    (r) => expect('a static cycle a.js -> b.js -> a.js is found', r.cycles.includes('a.js -> b.js -> a.js')));
  withFolder({ 'a.js': "export async function f() { return import('./b.js'); }\n", 'b.js': "import {\n  f,\n} from './a.js';\n" },
    (r) => expect('a cycle through import() is found', r.cycles.length === 1));
  withFolder({ 'a.js': "export * from './c.js';\n", 'b.js': "import './a.js';\n", 'c.js': "import { x } from './b.js';\n" },
    (r) => expect('a cycle through export-from and a bare import is found', r.cycles.includes('a.js -> c.js -> b.js -> a.js')));
  withFolder({
    'a.js': "// import { b } from './b.js';\nconst s = \"import { b } from './b.js'\";\nimport { c } from './c.js';\n",
    'b.js': "import { a } from './a.js';\n", 'c.js': 'export const c = `${1}`;\n',
  }, (r) => expect('imports in comments and strings are not edges', !r.cycles.length && r.graph.get('a.js').join() === 'c.js'));
  withFolder({ 'a.js': "import { z } from './zz.js';\n" }, (r) => expect('an import of a missing module is reported', r.missing.length === 1));

  withFolder({ 'a.js': fn('tooLong', MAX_LINES + 1), 'b.js': fn('justFits', MAX_LINES) },
    (r) => expect(`a ${MAX_LINES + 1}-line function fails and a ${MAX_LINES}-line one does not`,
      r.long.length === 1 && r.long[0].includes('tooLong') && r.long[0].includes(`${MAX_LINES + 1} lines`)));
  const tricky = "  const s = '}}}', t = \"{\", u = `}${'{'}}${ { a: 1 }.a }`;\n  // }\n  /* } */\n  const re = /\\}[}]/g;\n" +
    '  const half = 1 / 2, more = (half) / 2;\n';
  withFolder({ 'a.js': fn('tricky', MAX_LINES + 1, tricky) },
    (r) => expect('braces in strings, templates, comments and regexes do not end a function', r.long.length === 1 && r.long[0].includes('tricky')));
  withFolder({ 'a.js': `const arrow = async (x = (y) => y) => {\n${'  x();\n'.repeat(MAX_LINES - 1)}};\n` +
    `app.later = (e) => {\n  e();\n};\nconst plain = (1 + 2) * 3;\n` },
  (r) => expect('an arrow function with a default-parameter arrow is measured', r.long.length === 1 && r.long[0].includes('arrow') &&
      r.functions === 2));

  if (failures.length) {
    for (const f of failures) console.error(`self-test: FAIL: ${f}`);
    return false;
  }
  console.log('self-test: the checker finds cycles (static, dynamic, re-export), missing modules and long functions');
  return true;
}

function main(args) {
  const self = args[0] === '--self-test';
  const dir = self ? args[1] : args[0];
  if (!self && !dir) {
    console.error(`usage: node ${basename(process.argv[1])} [--self-test] STATIC_DIR`);
    return 2;
  }
  let ok = true;
  if (self) ok = selfTest() && ok;
  if (dir) ok = report(dir) && ok;
  return ok ? 0 : 1;
}

// run as a script, not when imported
if (process.argv[1] && import.meta.url === pathToFileURL(process.argv[1]).href) process.exit(main(process.argv.slice(2)));
