// The JavaScript package over the bad-input corpus (tests/data/bad/, made by
// make_bad.py): the same outcome as the CLI for every case, as a thrown
// Error with the same message, never a crash of the module.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const corpus = join(here, '..', 'data', 'bad');
const pkg = process.env.ARAP_PKG ?? join(here, '..', '..', 'pkg');
const { Deformer, meshPicture } = await import(join(pkg, 'node.js'));

const cases = readFileSync(join(corpus, 'cases.tsv'), 'utf8')
  .split('\n')
  .filter((line) => line.trim() && !line.startsWith('#'))
  .map((line) => {
    const [command, input, extra, exit, text] = line.split('\t');
    return { command, input, extra, exit, text: text ?? '' };
  })
  // The JavaScript module reads no key frames files: `arap animate` cases are the CLI's.
  .filter((c) => c.command !== 'animate');

// The CLI reads bytes; the JS API takes text, so bytes that are not UTF-8
// cannot reach it as an OBJ (TextDecoder would replace them).
function run({ command, input, extra }) {
  const bytes = readFileSync(join(corpus, input));
  if (command === 'mesh-image') {
    meshPicture(new Uint8Array(bytes));
    return;
  }
  const text = new TextDecoder('utf-8', { fatal: true }).decode(bytes);
  const d = Deformer.fromObj(text);
  try {
    d.setHandlesJson(readFileSync(join(corpus, extra), 'utf8'));
    const out = d.solve(d.currentTargets());
    assert.ok(out.every(Number.isFinite), 'non-finite output');
  } finally {
    d.free();
  }
}

test('every corpus case has the CLI outcome in the JavaScript package', () => {
  assert.ok(cases.length >= 40);
  const failures = [];
  for (const c of cases) {
    let error = null;
    try {
      run(c);
    } catch (e) {
      error = e;
    }
    if (error && !(error instanceof Error || error instanceof TypeError)) {
      failures.push(`${c.input}: threw a non-Error ${error}`);
    } else if (error && /unreachable|RuntimeError|panicked/.test(`${error.name} ${error.message}`)) {
      failures.push(`${c.input}: the module crashed: ${error.message}`);
    } else if (c.exit === '0' && error) {
      failures.push(`${c.input}: expected success, got ${error.message}`);
    } else if (c.exit === '1' && !error) {
      failures.push(`${c.input}: expected an error`);
    } else if (c.exit === '1' && error instanceof TypeError && /encoded data was not valid/.test(error.message)) {
      // Not UTF-8: refused before reaching the module, like the CLI's "not a text file".
    } else if (c.exit === '1' && !error.message.includes(c.text)) {
      failures.push(`${c.input}: message ${JSON.stringify(error.message)} lacks ${JSON.stringify(c.text)}`);
    }
  }
  assert.deepEqual(failures, []);
});
