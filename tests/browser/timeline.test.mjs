// Browser test of the timeline's editing: dragging a key marker moves the
// key and undo puts it back, onion skins draw the neighbouring keys' poses
// (tinted pixels when on, none when off), and the ZIP exports (PNG and OBJ
// frames) download with one entry per frame. Headless Chromium driven by
// playwright-core, like animation.test.mjs.
//
//   cargo xtask dist
//   ARAP_DIST=dist node --test tests/browser/timeline.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import { unzipSync } from 'fflate';
import { handlePoint, launch } from './harness.mjs';

let h;
let page;
const state = () => h.state();
const waitState = (pred, what, timeout) => h.waitState(pred, what, timeout);
const frames = (n) => h.frames(n);
const layout = async () => JSON.parse(await page.evaluate(() => globalThis.arapLayout()));

/** The screen point of time `t` on the track, on the key markers' row. */
async function trackPoint(t) {
  const [left, top, width, height] = (await layout()).overlays['timeline-track'];
  const s = await state();
  return [left + (t / s.track_span) * width, top + height / 2 + 6];
}

/** Drags with the mouse from `a` to `b` in `steps` moves, a frame each. */
async function drag(a, b, steps = 10) {
  await page.mouse.move(a[0], a[1]);
  await page.mouse.down();
  for (let i = 1; i <= steps; i++) {
    await page.mouse.move(a[0] + ((b[0] - a[0]) * i) / steps, a[1] + ((b[1] - a[1]) * i) / steps);
    await frames(1);
  }
  await page.mouse.up();
  await frames(2);
}

const near = (a, b, tol = 1e-6) => Math.abs(a - b) < tol;

before(async () => {
  h = await launch();
  page = h.page;
  await page.goto(h.baseUrl);
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  // The default character, with its starting pins.
  await waitState((s) => s.frames > 2 && s.handles.length > 0 && !s.busy, 'the first frame');
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) {
    console.log(h.consoleLines.join('\n'));
  }
  await h?.close();
});

test('a dragged key marker moves its key, and undo puts it back', async () => {
  let s = await state();
  assert.equal(s.keyframes, 0);
  const fps = s.fps;
  // A key at 0 s, then the last pin moved and keyed at 1 s.
  await page.keyboard.press('k');
  s = await waitState((s) => s.keyframes === 1, 'the first key');
  await page.mouse.click(...(await trackPoint(1.0)));
  s = await waitState((s) => near(s.time, 1.0, 0.5 / fps), 'the cursor at 1 s');
  const pin = s.handles.length - 1;
  const from = handlePoint(s.screen_vertices, s.triangles, s.handles[pin]);
  await drag(from, [from[0] + 70, from[1] - 50]);
  s = await waitState((s) => !s.busy, 'the drag');
  await page.keyboard.press('k');
  s = await waitState((s) => s.keyframes === 2, 'the second key');
  const keyed = s.key_times.slice();
  assert.ok(near(keyed[1], s.time, 1e-9), `the key is at the cursor: ${keyed}`);

  // Drag its marker to 2 s: one move per frame, the key follows.
  await drag(await trackPoint(keyed[1]), await trackPoint(2.0), 12);
  s = await waitState((s) => s.key_times[1] > 1.5, 'the moved key');
  console.log(`# key marker dragged from ${keyed[1]} s to ${s.key_times[1]} s`);
  assert.ok(near(s.key_times[1], 2.0, 1.01 / fps), `near 2 s (${s.key_times[1]})`);
  assert.ok(near(s.key_times[1] * fps, Math.round(s.key_times[1] * fps)), 'on the frame grid');
  assert.equal(s.key_times[0], 0);

  // One undo takes back the whole drag; a second one the key; redo both.
  await page.keyboard.press('Control+z');
  s = await waitState((s) => s.keyframes === 2 && near(s.key_times[1], keyed[1]), 'the key back at its time');
  assert.deepEqual(s.key_times, keyed);
  await page.keyboard.press('Control+z');
  s = await waitState((s) => s.keyframes === 1, 'the added key undone');
  await page.keyboard.press('Control+Shift+z');
  await page.keyboard.press('Control+Shift+z');
  s = await waitState((s) => s.keyframes === 2 && s.key_times[1] > 1.5, 'both redone');
  assert.equal(s.error, null);
});

/** Counts the pixels of `on` that differ from `off` in `rect` and are red-, or blue-dominant. */
function tintedPixels(off, on, rect) {
  let red = 0;
  let blue = 0;
  let changed = 0;
  const [left, top, width, height] = rect.map(Math.round);
  for (let y = Math.max(0, top); y < Math.min(on.height, top + height); y++) {
    for (let x = Math.max(0, left); x < Math.min(on.width, left + width); x++) {
      const i = (y * on.width + x) * on.channels;
      const [r, g, b] = [on.pixels[i], on.pixels[i + 1], on.pixels[i + 2]];
      const d = Math.abs(r - off.pixels[i]) + Math.abs(g - off.pixels[i + 1]) + Math.abs(b - off.pixels[i + 2]);
      if (d < 30) continue;
      changed += 1;
      if (r - Math.max(g, b) > 60) red += 1;
      if (b - r > 60 && b >= g) blue += 1;
    }
  }
  return { red, blue, changed };
}

test('onion skins: the keys before (red) and after (blue) the cursor, drawn when on, gone when off', async () => {
  // Between the two keys of the first test.
  let s = await state();
  assert.equal(s.keyframes, 2);
  await page.mouse.click(...(await trackPoint(s.key_times[1] / 2)));
  s = await waitState((s) => s.time > 0.2 && s.time < s.key_times[1] - 0.2, 'the cursor between the keys');
  await frames(3);
  assert.deepEqual(s.onion_keys, [], 'off by default');
  const canvas = (await layout()).panels.canvas;
  const off = await h.screenshot('onion-off.png');
  await page.keyboard.press('o');
  s = await waitState((s) => s.onion_keys.length === 2, 'the onion skins');
  assert.deepEqual(s.onion_keys, [0, 1]);
  await frames(3);
  const on = await h.screenshot('onion-on.png');
  const seen = tintedPixels(off, on, canvas);
  console.log(`# onion skins: ${seen.red} red and ${seen.blue} blue pixels of ${seen.changed} changed`);
  assert.ok(seen.red > 20, `the key before is drawn in red (${seen.red} px)`);
  assert.ok(seen.blue > 20, `the key after is drawn in blue (${seen.blue} px)`);
  // Off again: the canvas is as before.
  await page.keyboard.press('o');
  s = await waitState((s) => s.onion_keys.length === 0, 'no onion skins');
  await frames(3);
  const again = tintedPixels(off, await h.screenshot('onion-off-again.png'), canvas);
  assert.equal(again.red + again.blue, 0, `no tint when off: ${JSON.stringify(again)}`);
});

/** The entries of a downloaded ZIP, by name. */
async function downloadZip(key) {
  const download = page.waitForEvent('download', { timeout: 180_000 });
  await page.keyboard.press(key);
  const saved = await download;
  assert.match(saved.suggestedFilename(), /\.zip$/);
  const entries = unzipSync(new Uint8Array(fs.readFileSync(await saved.path())));
  await waitState((s) => s.export_progress === null, 'the end of the export');
  return { name: saved.suggestedFilename(), entries };
}

const frameNames = (n, ext) => Array.from({ length: n }, (_, i) => `frame_${String(i).padStart(4, '0')}.${ext}`);

test('ZIP exports: PNG frames and OBJ frames, one entry per frame', async () => {
  const s = await state();
  const first = s.key_times[0];
  const last = s.key_times[s.key_times.length - 1];
  const want = Math.floor((last - first) * s.fps + 1e-9) + 1;

  const png = await downloadZip('Shift+P');
  const pngNames = Object.keys(png.entries).sort();
  console.log(`# ${png.name}: ${pngNames.length} entries`);
  assert.deepEqual(pngNames, frameNames(want, 'png'));
  const signature = [0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a];
  for (const name of pngNames) {
    assert.deepEqual(Array.from(png.entries[name].slice(0, 8)), signature, `${name} is a PNG`);
  }

  const obj = await downloadZip('Shift+O');
  const objNames = Object.keys(obj.entries).sort();
  console.log(`# ${obj.name}: ${objNames.length} entries`);
  assert.deepEqual(objNames, frameNames(want, 'obj'));
  const vertices = (name) =>
    new TextDecoder()
      .decode(obj.entries[name])
      .split('\n')
      .filter((l) => l.startsWith('v '))
      .map((l) => l.split(/\s+/).slice(1, 3).map(Number));
  const firstFrame = vertices(objNames[0]);
  const lastFrame = vertices(objNames[objNames.length - 1]);
  assert.equal(firstFrame.length, s.vertices.length, 'every vertex of the mesh');
  assert.equal(lastFrame.length, s.vertices.length);
  const moved = Math.max(...firstFrame.map((p, i) => Math.hypot(p[0] - lastFrame[i][0], p[1] - lastFrame[i][1])));
  assert.ok(moved > 1e-3, `the frames follow the animation (${moved})`);
  assert.equal((await state()).error, null);
});

test('a pin turned with its ring while recording plays back turned', async () => {
  let s = await state();
  const pin = s.handles.length - 1;
  // Select the pin (a click on it) and make it an advanced pin (key A).
  const c = handlePoint(s.screen_vertices, s.triangles, s.handles[pin]);
  await page.mouse.click(c[0], c[1]);
  s = await waitState((s) => s.selected.includes(pin) && !s.busy, 'the pin selected');
  await page.keyboard.press('a');
  s = await waitState((s) => s.handles[pin].kind === 'advanced', 'an advanced pin');
  // Record after the last key: turn it a quarter turn with its ring.
  const last = s.key_times[s.key_times.length - 1];
  await page.mouse.click(...(await trackPoint(last + 0.5)));
  s = await waitState((s) => s.time > last + 0.3, 'the cursor after the keys');
  await page.keyboard.press('r');
  await waitState((s) => s.recording, 'record mode');
  const ring = 34; // pick::RING_RADIUS
  const p = handlePoint(s.screen_vertices, s.triangles, s.handles[pin]);
  await page.mouse.move(p[0] + ring, p[1]);
  await waitState((s) => s.hovered?.ring === pin, 'the ring hovered');
  await page.mouse.down();
  for (let k = 1; k <= 24; k++) {
    const a = ((Math.PI / 2) * k) / 24;
    await page.mouse.move(p[0] + ring * Math.cos(a), p[1] - ring * Math.sin(a));
    await frames(1);
  }
  await page.mouse.up();
  await frames(3);
  await page.keyboard.press('r');
  s = await waitState((s) => !s.recording, 'the end of the take');
  const turnedTo = s.handles[pin].rotation;
  assert.ok(turnedTo > 1.2, `the ring turned the pin (${turnedTo})`);

  // Play from the start: the pin turns in the played-back poses.
  await page.keyboard.press('Home');
  await page.keyboard.press('Space');
  await waitState((s) => s.playing, 'playback');
  let most = 0;
  const start = Date.now();
  while (Date.now() - start < 20_000) {
    const now = await state();
    most = Math.max(most, now.handles[pin].rotation ?? 0);
    if (most > 0.9 * turnedTo) break;
    await frames(1);
  }
  await page.keyboard.press('Space');
  console.log(`# playback turned the pin to ${most.toFixed(3)} rad (recorded ${turnedTo.toFixed(3)})`);
  assert.ok(most > 0.9 * turnedTo, `playback turns the pin (${most} of ${turnedTo})`);
  // One undo takes the whole take back.
  const keysBefore = s.keyframes;
  await page.keyboard.press('Control+z');
  s = await waitState((s) => s.keyframes < keysBefore, 'the take undone');
  assert.equal(s.error, null);
});

test('an export asked for while a new pin is placed in 150 keys waits for it without freezing the page', { timeout: 600_000 }, async () => {
  // A 126 x 81 grid (10 206 vertices), two pins, 150 keys at 25 fps.
  const cols = 126;
  const rows = 81;
  const lines = [];
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) lines.push(`v ${(c * 12.5) / (cols - 1)} ${(r * 8) / (rows - 1)} 0`);
  }
  for (let r = 0; r + 1 < rows; r++) {
    for (let c = 0; c + 1 < cols; c++) {
      const v = r * cols + c + 1;
      lines.push(`f ${v} ${v + 1} ${v + cols + 1}`, `f ${v} ${v + cols + 1} ${v + cols}`);
    }
  }
  const keyframes = [];
  for (let k = 0; k < 150; k++) {
    const a = (2 * Math.PI * k) / 150;
    keyframes.push({ time: k / 25, positions: [[0, 0], [12.5 - 2 + 2 * Math.cos(a), 3 * Math.sin(a)]] });
  }
  const scene = {
    format: 'arap-scene',
    version: 1,
    mesh: { name: 'grid150keys.obj', obj: lines.join('\n') + '\n' },
    pins: [
      { vertex: 0, position: [0, 0] },
      { vertex: cols - 1, position: [12.5, 0] },
    ],
    animation: { interpolation: 'catmull-rom', fps: 25, loop: false, time: 0, keyframes },
    view: { wireframe: false, texture: false, pins: true },
  };
  await h.dropFile('grid150keys.arap.json', JSON.stringify(scene));
  let s = await waitState((s) => !s.busy && s.vertices.length === cols * rows && s.keyframes === 150, 'the 150-key scene', 120_000);
  await frames(3);
  s = await state();
  // Watch the page's frames from the pin add to the download.
  await h.watchFrames();
  const top = s.screen_vertices[(rows - 1) * cols + (cols >> 1)];
  await page.mouse.click(top[0], top[1]);
  s = await waitState((s) => s.handles.length === 3, 'the third pin');
  assert.ok(s.pending_keys > 0, `the new pin waits to be placed in the keys (${s.pending_keys} pending)`);
  const download = page.waitForEvent('download', { timeout: 300_000 });
  const t0 = Date.now();
  await page.keyboard.press('Shift+G');
  // The export waits for the placement (which goes on a frame's budget at
  // a time) instead of placing every key in this frame.
  const during = await state();
  assert.ok(during.pending_keys > 0 && during.export_progress === null, `the export is queued (${during.pending_keys} keys pending)`);
  const glb = fs.readFileSync(await (await download).path());
  const seconds = (Date.now() - t0) / 1000;
  const gaps = (await h.frameGaps()).max;
  s = await waitState((s) => s.export_progress === null, 'the end of the export');
  console.log(`# 150 keys, a third pin, then Export glTF: download after ${seconds.toFixed(1)} s, ${glb.length} bytes, largest frame gap ${gaps.toFixed(0)} ms`);
  assert.equal(s.pending_keys, 0, 'every key has the new pin');
  assert.equal(s.error, null);
  assert.equal(glb.readUInt32LE(0), 0x46546c67, 'a binary glTF');
  // Placing all 150 keys in one frame took seconds; a frame's budget at a time never does.
  assert.ok(gaps < 1500, `the page kept drawing (largest frame gap ${gaps} ms)`);
});
