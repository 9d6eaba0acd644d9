// Browser test of the editor's animation: record a drag, play it back,
// export an animated GIF, save and re-open a scene, and the autosave that
// survives a reload. Headless Chromium (Debian's /usr/bin/chromium) driven
// by playwright-core, like editor.test.mjs.
//
//   cargo xtask dist
//   ARAP_DIST=dist node --test tests/browser/animation.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { bboxDiagonal, dist2, handlePoint, launch, root } from './harness.mjs';

/** The harness (server, browser, page helpers) and its page. */
let h;
let page;
const state = () => h.state();
const waitState = (pred, what, timeout) => h.waitState(pred, what, timeout);
const frames = (n) => h.frames(n);
const dropFile = (name, contents) => h.dropFile(name, contents);

// ---------------------------------------------------------------- helpers --

const handleScreen = (s, handle) => handlePoint(s.screen_vertices, s.triangles, handle);

/** The largest distance between corresponding vertices of two poses. */
function poseDistance(a, b) {
  let worst = 0;
  for (let i = 0; i < a.length; i++) worst = Math.max(worst, dist2(a[i], b[i]));
  return worst;
}

/**
 * Walks the blocks of a GIF (GIF89a spec): the logical screen size and,
 * per image, its descriptor's size and its graphic control delay.
 */
function parseGif(buf) {
  assert.equal(buf.toString('ascii', 0, 6), 'GIF89a', 'GIF signature');
  const width = buf.readUInt16LE(6);
  const height = buf.readUInt16LE(8);
  const flags = buf[10];
  let pos = 13;
  if (flags & 0x80) pos += 3 * (1 << ((flags & 7) + 1));
  const skipSubBlocks = () => {
    while (buf[pos] !== 0) pos += buf[pos] + 1;
    pos += 1;
  };
  const images = [];
  let delay = null;
  let loops = false;
  for (;;) {
    assert.ok(pos < buf.length, 'the GIF ends without a trailer');
    const block = buf[pos];
    if (block === 0x3b) break;
    if (block === 0x21) {
      const label = buf[pos + 1];
      if (label === 0xf9) delay = buf.readUInt16LE(pos + 4);
      if (label === 0xff && buf.toString('ascii', pos + 3, pos + 14) === 'NETSCAPE2.0') loops = true;
      pos += 2;
      skipSubBlocks();
    } else if (block === 0x2c) {
      const w = buf.readUInt16LE(pos + 5);
      const h = buf.readUInt16LE(pos + 7);
      const local = buf[pos + 9];
      pos += 10;
      if (local & 0x80) pos += 3 * (1 << ((local & 7) + 1));
      pos += 1; // LZW minimum code size
      skipSubBlocks();
      images.push({ w, h, delay });
    } else {
      throw new Error(`unknown GIF block 0x${block.toString(16)} at ${pos}`);
    }
  }
  return { width, height, images, loops };
}

/** The frame count of an export from the first key to the last. */
function expectedFrames(s) {
  const first = s.key_times[0];
  const last = s.key_times[s.key_times.length - 1];
  return Math.floor((last - first) * s.fps + 1e-9) + 1;
}

/**
 * The length of the scene autosaved in the page's IndexedDB (0 when there
 * is none), polled until `pred(length)` holds: the write runs in the
 * background after the editor counts the autosave.
 */
async function waitAutosaved(pred, timeout = 30_000) {
  const start = Date.now();
  for (;;) {
    const length = await page.evaluate(
      () =>
        new Promise((resolve) => {
          const open = indexedDB.open('arap-editor', 1);
          open.onerror = () => resolve(0);
          open.onsuccess = () => {
            const db = open.result;
            if (!db.objectStoreNames.contains('autosave')) return resolve(0);
            const get = db.transaction('autosave').objectStore('autosave').get('scene');
            get.onsuccess = () => resolve(get.result ? get.result.length : 0);
            get.onerror = () => resolve(0);
          };
        }),
    );
    if (pred(length)) return length;
    assert.ok(Date.now() - start < timeout, `the autosave in IndexedDB stayed at ${length} characters`);
    await frames(5);
  }
}

// ------------------------------------------------------------------ setup --

before(async () => {
  h = await launch();
  page = h.page;
  await page.goto(h.baseUrl);
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  await waitState((s) => s.frames > 0 && s.vertices.length > 0 && !s.busy, 'the first frame');
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) {
    console.log(h.consoleLines.join('\n'));
  }
  await h?.close();
});

// ------------------------------------------------------------------ tests --

/** Poses seen while recording: the dragged pin's screen point and the vertices. */
const recorded = [];
let picture;

test('record a drag, then play it back: the mesh moves through the recorded poses', async () => {
  const s0 = await state();
  assert.equal(s0.keyframes, 0, 'a fresh page has no key frames');
  assert.equal(s0.recording, false);
  assert.equal(s0.playing, false);

  picture = fs.readFileSync(path.join(root, 'assets', 'character.png'));
  await dropFile('character.png', picture);
  // The picture is read, then meshed in a worker: wait for its mesh, not the default figure's.
  let s = await waitState(
    (s) => !s.busy && s.error === null && s.picture !== null && s.vertices.length > 100 && s.handles.length === 0,
    'the picture mesh',
  );
  await frames(3);
  s = await state();

  // Pin the lowest and the highest vertex (screen y grows downwards).
  const order = s.screen_vertices.map((p, i) => [p[1], i]).sort((a, b) => a[0] - b[0]);
  const top = order[0][1];
  const bottom = order[order.length - 1][1];
  for (const [n, v] of [bottom, top].entries()) {
    const [x, y] = s.screen_vertices[v];
    await page.mouse.click(x, y);
    s = await waitState((s) => s.handles.length === n + 1 && !s.busy, `pin ${n + 1}`);
  }
  assert.deepEqual(s.handles.map((h) => h.vertex), [bottom, top]);

  // Record: drag the top pin along an arc.
  await page.keyboard.press('r');
  s = await waitState((s) => s.recording, 'record mode');
  const [x0, y0] = handleScreen(s, s.handles[1]);
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  const steps = 40;
  for (let i = 1; i <= steps; i++) {
    const a = (i / steps) * Math.PI;
    await page.mouse.move(x0 + 120 * Math.sin(a), y0 + 60 * (1 - Math.cos(a)));
    await frames(1);
    if (i % 8 === 0) {
      const now = await state();
      recorded.push({ pin: handleScreen(now, now.handles[1]), vertices: now.vertices });
    }
  }
  await page.mouse.up();
  await frames(3);
  await page.keyboard.press('r');
  s = await waitState((s) => !s.recording, 'the end of recording');
  const times = s.key_times;
  console.log(`# recorded ${times.length} key frames over ${(times[times.length - 1] - times[0]).toFixed(2)} s at ${s.fps} fps`);
  assert.ok(times.length >= 8, `dense samples: ${times.length} keys`);
  for (let k = 1; k < times.length; k++) {
    assert.ok(times[k] > times[k - 1], 'key times increase');
    const frames = (times[k] - times[k - 1]) * s.fps;
    assert.ok(Math.abs(frames - Math.round(frames)) < 1e-6, `keys on the frame grid: ${times[k]}`);
  }

  // Play (Space) and watch: the vertices change and pass through the recorded poses.
  await page.keyboard.press('Space');
  await waitState((s) => s.playing, 'playback');
  const diag = bboxDiagonal(s.rest);
  const duration = times[times.length - 1] - times[0];
  const seen = [];
  const start = Date.now();
  while (Date.now() - start < (duration + 0.5) * 1000 * 1.5 || seen.length < 20) {
    const now = await state();
    seen.push({ time: now.time, pin: handleScreen(now, now.handles[1]), vertices: now.vertices });
    await frames(1);
    if (Date.now() - start > 60_000) break;
  }
  const distinct = new Set(seen.map((p) => p.vertices[top].map((c) => c.toFixed(4)).join(','))).size;
  console.log(`# playback: ${seen.length} samples, ${distinct} distinct poses of the pinned vertex`);
  assert.ok(distinct >= 5, `the mesh moves during playback (${distinct} distinct poses)`);
  assert.ok(seen.some((p, i) => i > 0 && p.time < seen[i - 1].time), 'playback loops back to the start');
  for (const [n, pose] of recorded.entries()) {
    const nearestPin = Math.min(...seen.map((p) => dist2(p.pin, pose.pin)));
    const nearestPose = Math.min(...seen.map((p) => poseDistance(p.vertices, pose.vertices)));
    console.log(`# recorded pose ${n}: nearest playback pin ${nearestPin.toFixed(1)} px, vertices ${(nearestPose / diag * 100).toFixed(2)} % of the diagonal`);
    assert.ok(nearestPin < 30, `playback passes near recorded pin position ${n} (${nearestPin} px)`);
    assert.ok(nearestPose < 0.05 * diag, `playback passes near recorded pose ${n} (${nearestPose} vs diagonal ${diag})`);
  }
  await page.keyboard.press('Space');
  s = await waitState((s) => !s.playing, 'pause');
  assert.equal(s.error, null);
});

test('export an animated GIF: one frame per time step, at the frame size', async () => {
  const s = await state();
  const want = expectedFrames(s);
  const download = page.waitForEvent('download', { timeout: 180_000 });
  const t0 = Date.now();
  await page.keyboard.press('g');
  const progress = await waitState((s) => s.export_progress !== null, 'the export to start', 10_000);
  assert.equal(progress.export_progress[1], want, 'the export counts the frames');
  const file = await (await download).path();
  const seconds = (Date.now() - t0) / 1000;
  const gif = parseGif(fs.readFileSync(file));
  console.log(`# GIF: ${gif.images.length} frames of ${gif.width}x${gif.height} in ${seconds.toFixed(1)} s (${fs.statSync(file).size} bytes)`);
  assert.equal(gif.images.length, want);
  assert.deepEqual([gif.width, gif.height], [512, 512]);
  assert.ok(gif.images.every((im) => im.w === 512 && im.h === 512), 'every frame is full size');
  assert.ok(gif.loops, 'the GIF loops');
  assert.ok(gif.images.every((im) => im.delay === Math.round(100 / s.fps)), `delays of 1/${s.fps} s`);
  const after = await waitState((s) => s.export_progress === null, 'the end of the export');
  assert.equal(after.error, null);
});

test('export glTF: a valid .glb with the picture, one weights key per frame, that glTF-Transform reads', async () => {
  // The Node tests' packages (tests/js, installed by `cargo xtask test` with these).
  const js = path.join(root, 'tests', 'js', 'node_modules');
  const validator = (await import(path.join(js, 'gltf-validator', 'index.js'))).default;
  const { NodeIO } = await import(path.join(js, '@gltf-transform', 'core', 'dist', 'index.js'));
  const { KHRONOS_EXTENSIONS } = await import(path.join(js, '@gltf-transform', 'extensions', 'dist', 'index.js'));
  const s = await state();
  const want = expectedFrames(s);
  const download = page.waitForEvent('download', { timeout: 180_000 });
  await page.keyboard.press('Shift+G');
  const saved = await download;
  assert.match(saved.suggestedFilename(), /\.glb$/);
  const bytes = new Uint8Array(fs.readFileSync(await saved.path()));
  const report = await validator.validateBytes(bytes, { uri: saved.suggestedFilename(), maxIssues: 50 });
  const problems = report.issues.messages.filter((m) => m.severity <= 1);
  assert.equal(report.issues.numErrors, 0, JSON.stringify(problems));
  const doc = await new NodeIO().registerExtensions(KHRONOS_EXTENSIONS).readBinary(bytes);
  const [mesh] = doc.getRoot().listMeshes();
  const [primitive] = mesh.listPrimitives();
  assert.ok(primitive.getAttribute('POSITION').getCount() >= s.vertices.length, 'every vertex (seams may split)');
  assert.equal(primitive.getIndices().getCount(), 3 * s.triangles.length);
  const texture = primitive.getMaterial().getBaseColorTexture();
  assert.ok(texture, 'the picture is the texture');
  assert.equal(texture.getMimeType(), 'image/png');
  const [animation] = doc.getRoot().listAnimations();
  const sampler = animation.listChannels()[0].getSampler();
  assert.equal(sampler.getInput().getCount(), want, 'one weights key per exported frame');
  assert.ok(primitive.listTargets().length >= 2, 'the animation moves');
  console.log(`# glTF: ${want} frames as ${primitive.listTargets().length} morph targets, ${bytes.length} bytes`);
  const after = await waitState((s) => s.export_progress === null, 'the end of the export');
  assert.equal(after.error, null);
});

test('save the scene, open another mesh, drop the scene back: the work returns', async () => {
  const s = await state();
  const download = page.waitForEvent('download', { timeout: 30_000 });
  await page.keyboard.press('Control+Shift+S');
  const file = await (await download).path();
  const scene = JSON.parse(fs.readFileSync(file, 'utf8'));
  assert.equal(scene.format, 'arap-scene');
  assert.equal(scene.version, 1);
  assert.equal(scene.pins.length, 2);
  assert.equal(scene.animation.keyframes.length, s.keyframes);
  // A picture document keeps its picture file, not its texture again.
  assert.ok(scene.picture.file_base64.length > 100, 'the picture is in the scene');
  assert.equal(scene.texture, undefined, 'the texture is not stored twice');

  // Another mesh replaces the work...
  await dropFile('tri.obj', 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n');
  await waitState((s) => !s.busy && s.vertices.length === 3 && s.keyframes === 0, 'the other mesh');
  // ... a broken scene is an error that keeps it ...
  await dropFile('broken.arap.json', '{"format": "arap-scene", "version": 1, "mesh": 5}');
  let t = await waitState((s) => s.error !== null && s.error.includes('broken.arap.json'), 'the bad scene error');
  assert.equal(t.vertices.length, 3);
  // ... and the saved scene brings everything back.
  await dropFile('character.arap.json', fs.readFileSync(file));
  const keys = s.keyframes;
  t = await waitState((t) => !t.busy && t.keyframes === keys && t.handles.length === 2, 'the scene', 60_000);
  assert.deepEqual(t.handles, s.handles);
  assert.deepEqual(t.key_times, s.key_times);
  assert.equal(t.vertices.length, s.vertices.length);
  assert.ok(poseDistance(t.vertices, s.vertices) < 1e-9, 'the same pose');
});

test('autosave: a reload restores the pins and key frames', async () => {
  let s = await state();
  const saves = s.autosaves;
  // A change to save (the wireframe toggle), then wait for the autosave.
  await page.keyboard.press('w');
  s = await waitState((s) => s.autosaves > saves, 'an autosave', 20_000);
  const stored = await waitAutosaved((n) => n > 0);
  console.log(`# autosaved scene: ${(stored / 1e6).toFixed(2)} M characters in IndexedDB`);
  await page.reload();
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const back = await waitState(
    (t) => !t.busy && t.frames > 2 && t.handles.length === s.handles.length && t.keyframes === s.keyframes,
    'the restored scene',
    60_000,
  );
  assert.equal(back.error, null);
  assert.deepEqual(back.handles, s.handles);
  assert.deepEqual(back.key_times, s.key_times);
  assert.equal(back.vertices.length, s.vertices.length);
  assert.ok(poseDistance(back.vertices, s.vertices) < 1e-9, 'the same pose after the reload');
  assert.ok(!h.consoleLines.some((l) => /panicked|pageerror/.test(l)), h.consoleLines.join('\n'));
});

test('export time: 100 frames of a 10k-vertex textured mesh as a 512x512 GIF and as glTF', async () => {
  // A 125 x 80 grid (10 206 vertices) with texture coordinates, in a scene
  // with the character picture as its texture and three keys over 3.96 s at 25 fps.
  const cols = 126;
  const rows = 81;
  const lines = [];
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) lines.push(`v ${(c * 12.5) / (cols - 1)} ${(r * 8) / (rows - 1)} 0`);
  }
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) lines.push(`vt ${c / (cols - 1)} ${r / (rows - 1)}`);
  }
  for (let r = 0; r + 1 < rows; r++) {
    for (let c = 0; c + 1 < cols; c++) {
      const v = r * cols + c + 1;
      const [a, b, d, e] = [v, v + 1, v + cols + 1, v + cols];
      lines.push(`f ${a}/${a} ${b}/${b} ${d}/${d}`, `f ${a}/${a} ${d}/${d} ${e}/${e}`);
    }
  }
  const right = cols - 1;
  const scene = {
    format: 'arap-scene',
    version: 1,
    mesh: { name: 'grid10k.obj', obj: lines.join('\n') + '\n' },
    texture: { png_base64: picture.toString('base64') },
    pins: [
      { vertex: 0, position: [0, 0] },
      { vertex: right, position: [12.5, 0] },
    ],
    animation: {
      interpolation: 'catmull-rom',
      fps: 25,
      loop: true,
      time: 0,
      keyframes: [
        { time: 0, positions: [[0, 0], [12.5, 0]] },
        { time: 2, positions: [[0, 0], [9, 6]] },
        { time: 3.96, positions: [[0, 0], [11, 2]] },
      ],
    },
    view: { wireframe: false, texture: true, pins: true },
  };
  await dropFile('grid10k.arap.json', JSON.stringify(scene));
  const s = await waitState((s) => !s.busy && s.vertices.length === cols * rows && s.keyframes === 3, 'the 10k scene', 120_000);
  assert.equal(expectedFrames(s), 100);
  await frames(3);
  const download = page.waitForEvent('download', { timeout: 600_000 });
  const t0 = Date.now();
  await page.keyboard.press('g');
  const file = await (await download).path();
  const seconds = (Date.now() - t0) / 1000;
  const gif = parseGif(fs.readFileSync(file));
  console.log(`# web export: 100 frames of a 10k-vertex textured mesh as a 512x512 GIF in ${seconds.toFixed(1)} s (${(seconds * 10).toFixed(0)} ms per frame, ${fs.statSync(file).size} bytes)`);
  assert.equal(gif.images.length, 100);
  assert.deepEqual([gif.width, gif.height], [512, 512]);
  // The same 100 frames as binary glTF (texture embedded, one morph target per changing frame).
  await waitState((s) => s.export_progress === null, 'the end of the GIF export');
  const glbDownload = page.waitForEvent('download', { timeout: 600_000 });
  const t1 = Date.now();
  await page.keyboard.press('Shift+G');
  const glb = fs.readFileSync(await (await glbDownload).path());
  const glbSeconds = (Date.now() - t1) / 1000;
  console.log(`# web export: the same 100 frames as glTF (.glb) in ${glbSeconds.toFixed(1)} s, ${glb.length} bytes`);
  assert.equal(glb.readUInt32LE(0), 0x46546c67, 'a binary glTF (magic "glTF")');
  assert.equal(glb.readUInt32LE(8), glb.length, 'its header gives its length');
});

test('autosave of a scene too big for localStorage (a 10k mesh with a 2048 x 2048 texture) survives a reload', async () => {
  let s = await state();
  // A noisy texture (PNG barely compresses it) makes the scene tens of megabytes.
  const png = await page.evaluate(async () => {
    const canvas = new OffscreenCanvas(2048, 2048);
    const context = canvas.getContext('2d');
    const pixels = context.createImageData(2048, 2048);
    for (let i = 0; i < pixels.data.length; i += 65536) crypto.getRandomValues(pixels.data.subarray(i, i + 65536));
    for (let i = 3; i < pixels.data.length; i += 4) pixels.data[i] = 255;
    context.putImageData(pixels, 0, 0);
    const blob = await canvas.convertToBlob({ type: 'image/png' });
    const bytes = new Uint8Array(await blob.arrayBuffer());
    let binary = '';
    for (let i = 0; i < bytes.length; i += 0x8000) binary += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
    return btoa(binary);
  });
  assert.ok(png.length > 10e6, `the texture is ${png.length} characters`);
  // A 10k grid scene with that texture, dropped as a file.
  const cols = 125;
  const rows = 80;
  const lines = [];
  for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) lines.push(`v ${i / 10} ${j / 10} 0`);
  for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) lines.push(`vt ${i / cols} ${j / rows}`);
  const at = (i, j) => j * (cols + 1) + i + 1;
  for (let j = 0; j < rows; j++) {
    for (let i = 0; i < cols; i++) {
      const [a, b, c, d] = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
      lines.push(`f ${a}/${a} ${b}/${b} ${c}/${c}`, `f ${a}/${a} ${c}/${c} ${d}/${d}`);
    }
  }
  const big = {
    format: 'arap-scene',
    version: 1,
    mesh: { name: 'noisy.obj', obj: lines.join('\n') + '\n' },
    texture: { png_base64: png },
    pins: [
      { vertex: 0, position: [0, 0] },
      { vertex: cols, position: [11, 3] },
    ],
    view: { wireframe: false, texture: true, pins: true },
  };
  const saves = s.autosaves;
  await dropFile('noisy.arap.json', JSON.stringify(big));
  s = await waitState((s) => !s.busy && s.vertices.length === 10_206 && s.handles.length === 2 && s.keyframes === 0, 'the big scene', 120_000);
  await page.keyboard.press('w');
  s = await waitState((t) => t.autosaves > saves, 'an autosave of the big scene', 60_000);
  const stored = await waitAutosaved((n) => n > 10e6, 60_000);
  console.log(`# big autosave: ${(stored / 1e6).toFixed(1)} M characters in IndexedDB (localStorage holds about 5)`);
  assert.equal(s.error, null, 'the autosave reports no failure');
  await page.reload();
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const back = await waitState(
    (t) => !t.busy && t.frames > 2 && t.vertices.length === 10_206 && t.handles.length === 2,
    'the restored big scene',
    120_000,
  );
  assert.equal(back.error, null);
  assert.ok(poseDistance(back.vertices, s.vertices) < 1e-9, 'the same pose after the reload');
});
