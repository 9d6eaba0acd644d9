// Browser test of the page's start: the time from navigation to the first
// frame that shows the default document (median of three loads, printed for
// docs/performance.md), with the size of the wasm the page downloaded.
//
//   ARAP_DIST=dist node --test tests/browser/load.test.mjs
//
// The local server sends `Cache-Control: no-cache` without validators, so
// every load fetches and compiles the wasm afresh, as a first visit does.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import zlib from 'node:zlib';
import { launch } from './harness.mjs';

let h;

before(async () => {
  h = await launch();
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) {
    console.log(h.consoleLines.join('\n'));
  }
  await h?.close();
});

/** Loads `url` and returns the ms from navigation start to the first frame with the default document. */
async function timeToFirstFrame(url) {
  await h.page.goto(url);
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const s = await h.waitState((s) => s.frames > 0 && s.vertices.length > 0, 'the first frame with the document');
  assert.equal(s.error, null);
  return h.page.evaluate(() => performance.now());
}

test('the page draws its first frame with the default document; time and download size printed', async () => {
  const wasm = [];
  const onResponse = async (response) => {
    if (response.url().endsWith('.wasm')) {
      const body = await response.body().catch(() => null);
      if (body) wasm.push({ url: response.url(), raw: body.length, gzip: zlib.gzipSync(body, { level: 9 }).length });
    }
  };
  h.page.on('response', onResponse);
  const times = [];
  for (let i = 0; i < 3; i++) times.push(await timeToFirstFrame(h.baseUrl));
  h.page.off('response', onResponse);
  times.sort((a, b) => a - b);
  assert.ok(wasm.length > 0, 'the page downloads its wasm');
  const first = wasm[0];
  console.log(
    `# time to first frame: median ${times[1].toFixed(0)} ms (${times.map((t) => t.toFixed(0)).join(', ')}); ` +
      `wasm ${new URL(first.url).pathname} ${(first.raw / 1e6).toFixed(2)} MB (${(first.gzip / 1e6).toFixed(2)} MB gzip -9)`,
  );
  // A generous bound (SwiftShader on 2 shared cores): a start that hangs fails.
  assert.ok(times[1] < 30_000, `first frame after ${times[1].toFixed(0)} ms`);
});
