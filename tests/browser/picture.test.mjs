// Browser test of pictures in the web editor (and of its panic recovery):
//
//   cargo xtask dist && ARAP_DIST=dist node --test tests/browser/picture.test.mjs
//
// Drops assets/character.png, pins and drags it and checks with screenshot
// pixels that the picture moved; changes the density and checks the pins kept
// their image points; exports a PNG; meshes big generated pictures in the Web
// Worker while checking that the page keeps drawing; cancels one; and makes
// the app panic (`?test-panic`) to check the message and the restart.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import {
  launch,
  root,
  handlePoint,
  dist2,
  gridObj,
  decodePng,
  patch,
  colourDistance,
  discPng,
} from './harness.mjs';

let h;
const BACKGROUND = [44, 47, 54];

before(async () => {
  h = await launch();
});

after(async () => {
  if (h?.consoleLines.some((l) => /pageerror/.test(l))) console.log(h.consoleLines.join('\n'));
  await h?.close();
});

/** Where the image point `p` (rest coordinates) is on screen now, or null outside the mesh. */
function screenOfRest(s, p) {
  for (const tri of s.triangles) {
    const [a, b, c] = tri.map((v) => s.rest[v]);
    const d = (b[1] - c[1]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[1] - c[1]);
    const w0 = ((b[1] - c[1]) * (p[0] - c[0]) + (c[0] - b[0]) * (p[1] - c[1])) / d;
    const w1 = ((c[1] - a[1]) * (p[0] - c[0]) + (a[0] - c[0]) * (p[1] - c[1])) / d;
    const w2 = 1 - w0 - w1;
    if (w0 >= -1e-9 && w1 >= -1e-9 && w2 >= -1e-9) {
      return [0, 1].map((k) => w0 * s.screen_vertices[tri[0]][k] + w1 * s.screen_vertices[tri[1]][k] + w2 * s.screen_vertices[tri[2]][k]);
    }
  }
  return null;
}

test('the first visit shows the hint over the default character', async () => {
  await h.page.goto(h.baseUrl);
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const s = await h.waitState((s) => s.frames > 2 && s.vertices.length > 0, 'the first frames');
  assert.equal(s.welcome, true, 'the hint is shown');
  assert.equal(s.picture?.width, 512, 'the default document is the bundled character');
  assert.equal(s.progress, null);
});

test('Open... opens a file chooser on the web; the chosen picture opens', async () => {
  const s0 = await h.state();
  // The toolbar's Open... button (top left of the 1280 x 800 page). Ctrl+O
  // does the same, but headless Chromium sometimes keeps that key for its
  // own Open File, which made this test flaky.
  // The click is held for 80 ms, as a person's is: a press and release
  // that reach the page between two frames were once seen to open nothing
  // (one CI run in many). If no chooser appears, click once more and say so.
  let chooser = null;
  for (let attempt = 1; attempt <= 2 && chooser === null; attempt++) {
    const waiting = h.page.waitForEvent('filechooser', { timeout: 15_000 }).catch(() => null);
    await h.page.mouse.click(84, 12, { delay: 80 });
    chooser = await waiting;
    if (chooser === null) console.log(`# Open... click ${attempt} opened no file chooser`);
  }
  assert.ok(chooser, 'the Open... button opens a file chooser');
  // Another picture than the default character, so that its mesh is new.
  await chooser.setFiles(path.join(root, 'assets', 'ring.png'));
  const s = await h.waitState((s) => s.picture !== null && !s.busy && s.handles.length === 0, 'the chosen picture');
  assert.equal(s.picture.density, 40);
  assert.notEqual(s.vertices.length, s0.vertices.length);
});

test('drop the bundled picture, pin and drag: the picture moves on screen', async () => {
  const png = fs.readFileSync(path.join(root, 'assets', 'character.png'));
  const source = decodePng(png);
  await h.dropFile('character.png', png);
  let s = await h.waitState((s) => s.picture !== null && !s.busy && s.error === null, 'the picture mesh');
  assert.equal(s.welcome, false, 'the hint goes away after a load');
  assert.deepEqual([s.picture.width, s.picture.height], [source.width, source.height]);
  console.log(`# character.png: ${s.vertices.length} vertices at density ${s.picture.density}, meshed in ${s.picture.mesh_ms?.toFixed(0)} ms (worker, request to result)`);
  assert.equal(s.wireframe, false, 'a picture opens without its wireframe (compare the texture alone)');
  await h.frames(4);
  s = await h.state();
  const restState = s;
  const before = await h.screenshot('picture-rest.png');

  // Pins at the lowest and the highest vertex; drag the top one right by 150 px.
  const byY = s.rest.map((p, i) => [p[1], i]).sort((a, b) => a[0] - b[0]);
  const [bottom, top] = [byY[0][1], byY[byY.length - 1][1]];
  for (const [n, v] of [bottom, top].entries()) {
    const [x, y] = s.screen_vertices[v];
    await h.page.mouse.click(x, y);
    s = await h.waitState((s) => s.handles.length === n + 1 && !s.busy, `pin ${n + 1}`);
  }
  const [x0, y0] = s.screen_vertices[top];
  await h.page.mouse.move(x0, y0);
  await h.page.mouse.down();
  for (let i = 1; i <= 10; i++) {
    await h.page.mouse.move(x0 + 15 * i, y0);
    await h.frames(1);
  }
  await h.page.mouse.up();
  s = await h.waitState((s) => !s.busy && Math.abs(s.screen_vertices[top][0] - (x0 + 150)) < 2, 'the drag');
  await h.frames(3);
  s = await h.state();
  const after = await h.screenshot('picture-dragged.png');

  // Image points of the upper half that moved more than 30 px: their colour
  // went with them, and their old place changed.
  let matched = 0;
  let followed = 0;
  let changed = 0;
  const pins = s.handles.map((p) => handlePoint(s.screen_vertices, s.triangles, p));
  for (let t = 0; t < s.triangles.length; t += 3) {
    const tri = s.triangles[t];
    const was = [0, 1].map((k) => tri.reduce((a, v) => a + restState.screen_vertices[v][k], 0) / 3);
    const now = [0, 1].map((k) => tri.reduce((a, v) => a + s.screen_vertices[v][k], 0) / 3);
    if (dist2(was, now) < 30 || pins.some((p) => dist2(p, now) < 14 || dist2(p, was) < 14)) continue;
    const colour = patch(before, was[0], was[1]);
    if (colourDistance(colour, BACKGROUND) < 30) continue; // transparent there
    matched++;
    if (colourDistance(patch(after, now[0], now[1]), colour) < 40) followed++;
    if (colourDistance(patch(after, was[0], was[1]), colour) > 25) changed++;
  }
  console.log(`# moved image points: ${matched}; colour followed ${followed}, old place changed ${changed}`);
  assert.ok(matched >= 20, `enough image points moved (${matched})`);
  assert.ok(followed >= 0.8 * matched, `the picture's colours moved with the mesh (${followed} of ${matched})`);
  assert.ok(changed >= 0.5 * matched, `the dragged region's old place changed (${changed} of ${matched})`);
});

test('changing the density remeshes and keeps each pin on its image point', async () => {
  let s = await h.state();
  const density = s.picture.density;
  const oldRest = s.handles.map((p) => handlePoint(s.rest, s.triangles, p));
  const oldTargets = s.handles.map((p) => p.position);
  const oldVertices = s.vertices.length;
  for (let i = 0; i < 3; i++) await h.page.keyboard.press(']');
  s = await h.waitState(
    (s) => s.picture.density > density && s.progress === null && !s.busy && s.vertices.length !== oldVertices,
    'the remesh',
  );
  console.log(`# density ${density} -> ${s.picture.density}: ${oldVertices} -> ${s.vertices.length} vertices in ${s.picture.mesh_ms?.toFixed(0)} ms`);
  assert.equal(s.error, null);
  assert.equal(s.handles.length, oldRest.length, 'every pin kept');
  for (const [k, p] of s.handles.entries()) {
    const rest = handlePoint(s.rest, s.triangles, p);
    assert.ok(dist2(rest, oldRest[k]) < 1.5, `pin ${k} kept its image point: ${rest} vs ${oldRest[k]}`);
    assert.ok(dist2(p.position, oldTargets[k]) < 1e-9, `pin ${k} kept its target`);
    // And the solve puts it there.
    const at = handlePoint(s.vertices, s.triangles, p);
    assert.ok(dist2(at, p.position) < 0.5, `pin ${k} is on its target: ${at} vs ${p.position}`);
  }
  // Undo still works on the new mesh: the drag is undone, then redone.
  const dragged = s.handles[1].position;
  await h.page.keyboard.press('Control+z');
  s = await h.waitState((s) => !s.busy && dist2(s.handles[1].position, dragged) > 100, 'the undo');
  const top = s.handles[1];
  assert.ok(dist2(top.position, handlePoint(s.rest, s.triangles, top)) < 1e-6, 'undo put the pin back on its rest point');
  await h.page.keyboard.press('Control+Shift+z');
  s = await h.waitState((s) => !s.busy && dist2(s.handles[1].position, dragged) < 1e-9, 'the redo');
});

test('Export PNG downloads the deformed picture at the source size', async () => {
  const s = await h.state();
  const download = h.page.waitForEvent('download', { timeout: 60_000 });
  const t0 = Date.now();
  await h.page.keyboard.press('Control+e');
  const d = await download;
  const ms = Date.now() - t0;
  assert.equal(d.suggestedFilename(), 'character-deformed.png');
  const png = decodePng(fs.readFileSync(await d.path()));
  console.log(`# PNG export: ${png.width} x ${png.height} in ${ms} ms (key press to download)`);
  assert.deepEqual([png.width, png.height], [s.picture.width, s.picture.height]);
  assert.equal(png.channels, 4, 'with alpha');
  let opaque = 0;
  let clear = 0;
  for (let i = 3; i < png.pixels.length; i += 4) {
    if (png.pixels[i] === 255) opaque++;
    else if (png.pixels[i] === 0) clear++;
  }
  assert.ok(opaque > 1000 && clear > 1000, `opaque ${opaque} and transparent ${clear} pixels`);
  // It is the deformed picture: its shape differs from the source's.
  const source = decodePng(fs.readFileSync(path.join(root, 'assets', 'character.png')));
  let differ = 0;
  for (let i = 3; i < png.pixels.length; i += 4) if (Math.abs(png.pixels[i] - source.pixels[i]) > 128) differ++;
  console.log(`# exported alpha differs from the source's at ${differ} pixels`);
  assert.ok(differ > 1000, `the export shows the deformation (${differ} pixels differ)`);
});

/** Drops a generated `size` x `size` picture and watches the page while the worker meshes it. */
async function meshBig(size) {
  const png = discPng(size);
  await h.dropFile(`disc${size}.png`, png);
  const start = await h.state();
  const fractions = [];
  let answers = 0;
  const t0 = Date.now();
  let last = t0;
  let maxGap = 0;
  let s = start;
  for (;;) {
    s = await h.state(); // the page answers while the worker works
    answers++;
    // (Until the result: opening it, e.g. uploading the texture, is a frame of its own.)
    if (s.progress !== null) maxGap = Math.max(maxGap, Date.now() - last);
    last = Date.now();
    if (s.progress) fractions.push(s.progress.fraction);
    if (s.picture?.width === size && !s.busy && s.progress === null) break;
    if (s.error) throw new Error(s.error);
    if (Date.now() - t0 > 300_000) throw new Error(`timed out meshing ${size}`);
    await h.frames(1);
  }
  const frames = s.frames - start.frames;
  console.log(
    `# ${size} x ${size} picture (${png.length} bytes): meshed in ${s.picture.mesh_ms.toFixed(0)} ms in the worker ` +
      `(request to result); ${s.vertices.length} vertices; ${frames} frames and ${answers} arapState answers meanwhile; ` +
      `progress seen: ${fractions.length} values up to ${Math.max(0, ...fractions).toFixed(2)}; ` +
      `longest wait for an answer while meshing ${maxGap} ms`,
  );
  return { s, frames, fractions, maxGap };
}

test('big pictures mesh in the worker while the page keeps drawing', { timeout: 600_000 }, async () => {
  await meshBig(1000);
  await meshBig(4000);
  // 8000 x 8000 takes seconds in the worker: the page must answer all along
  // (meshing on the page's thread would block it for all that time).
  const { s, frames, fractions, maxGap } = await meshBig(8000);
  assert.ok(frames >= 5, `frames kept coming while meshing (${frames})`);
  assert.ok(fractions.some((f) => f > 0 && f < 1), `a progress bar showed (${fractions})`);
  assert.ok(maxGap < Math.max(300, 0.5 * s.picture.mesh_ms), `the page answered all along (longest wait ${maxGap} ms)`);
});

test('Escape cancels a meshing under way and keeps the document', async () => {
  const s0 = await h.state();
  await h.dropFile('cancel.png', discPng(5000));
  await h.waitState((s) => s.progress !== null, 'the progress');
  await h.page.keyboard.press('Escape');
  const s = await h.waitState((s) => s.progress === null && !s.busy, 'the cancel', 10_000);
  await h.frames(20);
  const later = await h.state();
  assert.equal(later.vertices.length, s0.vertices.length, 'the document stayed');
  assert.equal(later.error, null);
  assert.equal(s.picture.width, s0.picture.width);
});

test('a file dropped while the page still loads, or beside the canvas, opens in the editor', async () => {
  // Its own page, whose wasm is held back so that the drop surely comes
  // before the editor listens (a new user drops at once; the browser would
  // otherwise show the file in place of the page, or the start-up character
  // would replace it).
  const own = await launch();
  try {
    await own.page.route('**/*.wasm', async (route) => {
      await new Promise((resolve) => setTimeout(resolve, 1500));
      await route.continue();
    });
    await own.page.goto(own.baseUrl + '?test-panic', { waitUntil: 'domcontentloaded' });
    await own.page.waitForSelector('#arap-canvas', { state: 'attached' });
    assert.equal(await own.page.evaluate(() => typeof globalThis.arapStats), 'undefined', 'the editor had not started');
    await own.dropFile('early.obj', gridObj(6, 4, 5, 3));
    await own.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
    await own.waitState((s) => s.vertices.length === 24 && !s.busy, 'the early drop opened');
    await own.frames(10);
    let s = await own.state();
    assert.equal(s.vertices.length, 24, 'the early drop stays open');
    // Beside the canvas (the page's body): opened as well.
    await own.dropFile('beside.obj', gridObj(5, 5, 4, 4), 'body');
    s = await own.waitState((s) => s.vertices.length === 25 && !s.busy, 'the drop beside the canvas opened');
    assert.equal(s.error, null);
    assert.ok(!own.consoleLines.some((l) => /pageerror|panicked/.test(l)), own.consoleLines.join('\n'));
    // Dropped on the message of a stopped editor: the restart opens it
    // (rather than the last file).
    await own.page.evaluate(() => globalThis.arapDebugPanic());
    await own.page.locator('#crash').waitFor({ state: 'visible', timeout: 10_000 });
    await own.dropFile('after-crash.obj', gridObj(4, 4, 3, 3), '#crash');
    await own.page.evaluate(() => delete globalThis.arapState);
    await own.page.locator('#crash-reload').click();
    await own.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
    await own.waitState((s) => s.vertices.length === 16 && !s.busy, 'the file dropped on the crash message');
  } finally {
    await own.close();
  }
});

test('a panic shows a message; the restart re-opens the last file and works', async () => {
  await h.page.goto(h.baseUrl + '?test-panic');
  await h.page.waitForFunction(() => typeof globalThis.arapDebugPanic === 'function', null, { timeout: 60_000 });
  await h.waitState((s) => s.frames > 1, 'the first frames');
  const cols = 9;
  await h.dropFile('kept.obj', gridObj(cols, 3, 4, 1));
  let s = await h.waitState((s) => s.vertices.length === 3 * cols && !s.busy, 'the mesh');
  await h.frames(5);
  s = await h.state();
  // A pose to keep: a pin at each end, the right one dragged up 40 px.
  const [p, q] = [s.screen_vertices[cols], s.screen_vertices[2 * cols - 1]];
  await h.page.mouse.click(p[0], p[1]);
  await h.page.mouse.move(q[0], q[1]);
  await h.page.mouse.down();
  for (let k = 1; k <= 4; k++) await h.page.mouse.move(q[0], q[1] - 10 * k);
  await h.page.mouse.up();
  const posed = await h.waitState(
    (s) => s.handles.length === 2 && !s.busy && Math.abs(s.screen_vertices[2 * cols - 1][1] - (q[1] - 40)) < 2,
    'the pose',
  );
  await h.page.evaluate(() => globalThis.arapDebugPanic());
  await h.page.locator('#crash').waitFor({ state: 'visible', timeout: 10_000 });
  const message = await h.page.locator('#crash-message').textContent();
  console.log(`# panic message shown: ${message}`);
  assert.match(message, /test panic/);
  // The dead instance's hook goes; the restarted editor defines its own.
  await h.page.evaluate(() => delete globalThis.arapState);
  await h.page.locator('#crash-reload').click();
  await h.page.locator('#crash').waitFor({ state: 'hidden', timeout: 10_000 });
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  // The restarted editor has the last file and the pose again.
  s = await h.waitState(
    (s) => s.vertices.length === 3 * cols && !s.busy && s.frames > 2 && s.handles.length === 2,
    'the re-opened mesh with its pins',
  );
  assert.deepEqual(s.handles, posed.handles, 'the pins are back');
  const worst = Math.max(...s.vertices.map((v, i) => dist2(v, posed.vertices[i])));
  assert.ok(worst < 1e-9, `the pose is back (${worst})`);
  await h.frames(5);
  s = await h.state();
  // Two more pins on the bottom row, one dragged up 50 px: the restarted editor works.
  const [a, b] = [s.screen_vertices[0], s.screen_vertices[cols - 1]];
  await h.page.mouse.click(a[0], a[1]);
  await h.page.mouse.move(b[0], b[1]);
  await h.page.mouse.down();
  for (let k = 1; k <= 5; k++) await h.page.mouse.move(b[0], b[1] - 10 * k);
  await h.page.mouse.up();
  s = await h.waitState(
    (s) => s.handles.length === 4 && !s.busy && Math.abs(s.screen_vertices[cols - 1][1] - (b[1] - 50)) < 2,
    'the restarted editor following a drag',
    10_000,
  );
  assert.equal(s.error, null);
});
