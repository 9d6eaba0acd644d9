// Browser test of web/examples/: the page that uses only the JavaScript
// package (no editor) loads, pins and drags, and the picture changes.
//
//   ARAP_DIST=dist node --test tests/browser/example.test.mjs
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const dist = path.resolve(process.env.ARAP_DIST ?? path.join(here, '..', '..', 'dist'));
const MIME = { '.html': 'text/html', '.js': 'text/javascript', '.wasm': 'application/wasm', '.png': 'image/png' };
let server, context, page, baseUrl;

before(async () => {
  server = await new Promise((resolve) => {
    const s = http.createServer((req, res) => {
      let rel = decodeURIComponent(new URL(req.url, 'http://x').pathname);
      if (rel.endsWith('/')) rel += 'index.html';
      const file = path.join(dist, path.normalize(rel));
      if (!file.startsWith(dist) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
        res.writeHead(404).end();
        return;
      }
      res.writeHead(200, { 'Content-Type': MIME[path.extname(file)] ?? 'application/octet-stream' });
      fs.createReadStream(file).pipe(res);
    });
    s.listen(0, '127.0.0.1', () => resolve(s));
  });
  baseUrl = `http://127.0.0.1:${server.address().port}`;
  context = await chromium.launchPersistentContext(fs.mkdtempSync(path.join(os.tmpdir(), 'arap-example-')), {
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
  page = await context.newPage();
});

after(async () => {
  await context?.close();
  server?.close();
});

const state = async () => JSON.parse(await page.evaluate(() => globalThis.exampleState()));
const pixels = () => page.evaluate(() => {
  const c = document.getElementById('canvas');
  return Array.from(c.getContext('2d').getImageData(0, 0, c.width, c.height).data);
});

test('the package-only example loads, pins, drags and redraws the picture', async () => {
  await page.goto(`${baseUrl}/examples/`);
  await page.waitForFunction(() => globalThis.exampleState && JSON.parse(globalThis.exampleState()).ready, null,
    { timeout: 30000 });
  const before = await pixels();
  const opaque = before.filter((_, i) => i % 4 === 3 && before[i] > 0).length;
  assert.ok(opaque > 10000, `only ${opaque} pixels drawn`);

  // Pin the lowest and the highest vertex, then drag the highest one 80 px right.
  const s = await state();
  const ys = s.screen_vertices.map((p) => p[1]);
  const low = s.screen_vertices[ys.indexOf(Math.max(...ys))];
  const high = s.screen_vertices[ys.indexOf(Math.min(...ys))];
  await page.mouse.click(low[0], low[1]);
  await page.mouse.move(high[0], high[1]);
  await page.mouse.down();
  for (let k = 1; k <= 8; k++) await page.mouse.move(high[0] + 10 * k, high[1] + 2 * k);
  await page.mouse.up();
  const after = await state();
  assert.equal(after.error, null);
  assert.equal(after.pins.length, 2);
  const moved = after.pins[1].screen;
  assert.ok(Math.hypot(moved[0] - (high[0] + 80), moved[1] - (high[1] + 16)) < 2, `pin at ${moved}`);
  const now = await pixels();
  let changed = 0;
  for (let i = 3; i < now.length; i += 4) if ((now[i] > 0) !== (before[i] > 0)) changed++;
  assert.ok(changed > 2000, `only ${changed} pixels changed coverage`);
  fs.mkdirSync(path.join(here, 'out'), { recursive: true });
  await page.screenshot({ path: path.join(here, 'out', 'example.png') });
});
