// Browser test of the web editor: headless Chromium (Debian's /usr/bin/chromium)
// driven by playwright-core.
//
//   cargo xtask test                      (builds dist/ and the CLI, then runs this)
//   ARAP_DIST=dist ARAP_BIN=target/release/arap node --test tests/browser/
//
// It serves dist/ on 127.0.0.1 (a free port), drops an OBJ on the canvas,
// clicks three vertices, drags one pin by 100 px, and checks the result
// against `arap deform` (the CLI) for the same handles. It also measures the
// time to the first frame and the frame time while dragging a 10k-vertex mesh.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { bboxDiagonal, decodePng, dist2, handlePoint, launch, outDir, root } from './harness.mjs';

const arapBin = process.env.ARAP_BIN ?? path.join(root, 'target', 'release', 'arap');

/** The harness (server, browser, page helpers), its page, and a scratch directory. */
let h;
let page;
let workDir;
const state = () => h.state();
const waitState = (pred, what, timeout) => h.waitState(pred, what, timeout);
const frames = (n) => h.frames(n);
const dropFile = (name, contents) => h.dropFile(name, contents);

// ---------------------------------------------------------------- helpers --

/**
 * A grid mesh of `cols` x `rows` vertices over [0, width] x [0, height], as
 * OBJ text, its squares split along alternating diagonals.
 */
function gridObj(cols, rows, width, height) {
  const lines = [`# ${cols} x ${rows} grid written by editor.test.mjs`];
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) {
      lines.push(`v ${(c * width) / (cols - 1)} ${(r * height) / (rows - 1)} 0`);
    }
  }
  for (let r = 0; r + 1 < rows; r++) {
    for (let c = 0; c + 1 < cols; c++) {
      const v = r * cols + c + 1;
      if ((r + c) % 2 === 0) {
        lines.push(`f ${v} ${v + 1} ${v + cols + 1}`, `f ${v} ${v + cols + 1} ${v + cols}`);
      } else {
        lines.push(`f ${v} ${v + 1} ${v + cols}`, `f ${v + 1} ${v + cols + 1} ${v + cols}`);
      }
    }
  }
  return lines.join('\n') + '\n';
}

const handleScreen = (s, handle) => handlePoint(s.screen_vertices, s.triangles, handle);

/** Distinct colours and luminance standard deviation of a PNG. */
function pngStats(buf) {
  const { width, height, channels, pixels } = decodePng(buf);
  const colours = new Set();
  let sum = 0;
  let sum2 = 0;
  const n = width * height;
  for (let i = 0; i < n; i++) {
    const [r, g, b] = [pixels[i * channels], pixels[i * channels + 1], pixels[i * channels + 2]];
    colours.add((r << 16) | (g << 8) | b);
    const l = 0.299 * r + 0.587 * g + 0.114 * b;
    sum += l;
    sum2 += l * l;
  }
  const mean = sum / n;
  return { width, height, colours: colours.size, stddev: Math.sqrt(Math.max(0, sum2 / n - mean * mean)) };
}

async function screenshotNotBlank(name) {
  const file = path.join(outDir, name);
  const png = await page.locator('#arap-canvas').screenshot({ path: file });
  const stats = pngStats(png);
  console.log(`# screenshot ${file}: ${stats.width}x${stats.height}, ${stats.colours} colours, luminance stddev ${stats.stddev.toFixed(1)}`);
  assert.ok(stats.colours >= 20 && stats.stddev >= 5, `the canvas looks blank: ${JSON.stringify(stats)}`);
}

function readObjVertices(text) {
  return text
    .split('\n')
    .filter((l) => /^v\s/.test(l))
    .map((l) => l.trim().split(/\s+/).slice(1, 3).map(Number));
}

// ------------------------------------------------------------------ setup --

before(async () => {
  workDir = fs.mkdtempSync(path.join(os.tmpdir(), 'arap-browser-'));
  h = await launch({ hasTouch: true });
  page = h.page;
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) {
    console.log(h.consoleLines.join('\n'));
  }
  await h?.close();
  if (workDir) fs.rmSync(workDir, { recursive: true, force: true });
});

// ------------------------------------------------------------------ tests --

test('the editor starts and draws the default character, pinned and ready to drag', async () => {
  const t0 = Date.now();
  await page.goto(h.baseUrl);
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const s = await waitState((s) => s.frames > 0 && s.vertices.length > 0, 'the first frame');
  const sinceNavigation = await page.evaluate(() => performance.now());
  console.log(`# time to first frame: ${sinceNavigation.toFixed(0)} ms after navigation start (${Date.now() - t0} ms wall)`);
  assert.equal(s.error, null);
  assert.equal(s.vertices.length, s.rest.length);
  assert.equal(s.screen_vertices.length, s.vertices.length);
  // The bundled character, meshed at load, with its feet and a hand pinned.
  assert.ok(s.picture, 'the default document is a picture');
  assert.equal(s.handles.length, 3);
  await frames(3);
  await screenshotNotBlank('default.png');
  // Every resource the page asks for is there (the icon included).
  const missing = h.consoleLines.filter((l) => /Failed to load resource/.test(l));
  assert.deepEqual(missing, [], 'no request fails');
  const icon = await page.evaluate(async () => (await fetch(document.querySelector('link[rel=icon]').href)).status);
  assert.equal(icon, 200, 'the icon is served');
});

test('drop an OBJ, pin three vertices, drag one by 100 px: matches the CLI', async () => {
  const cols = 41;
  const rows = 9;
  const objText = gridObj(cols, rows, 8, 1.6);
  const objPath = path.join(workDir, 'bar.obj');
  fs.writeFileSync(objPath, objText);
  await dropFile('bar.obj', objText);
  let s = await waitState((s) => s.vertices.length === cols * rows && !s.busy, 'the dropped mesh');
  assert.equal(s.error, null);
  assert.equal(s.triangles.length, 2 * (cols - 1) * (rows - 1));
  await frames(2);
  s = await state();

  // Left end, centre, right end of the middle row.
  const mid = Math.floor(rows / 2);
  const picks = [mid * cols, mid * cols + Math.floor(cols / 2), mid * cols + cols - 1];
  for (const [n, v] of picks.entries()) {
    const [x, y] = s.screen_vertices[v];
    await page.mouse.click(x, y);
    s = await waitState((s) => s.handles.length === n + 1, `pin ${n + 1}`);
  }
  s = await waitState((s) => !s.busy, 'the factorisation');
  assert.deepEqual(
    s.handles.map((h) => h.vertex),
    picks,
    `clicks on vertices make vertex pins: ${JSON.stringify(s.handles)}`,
  );
  const before = s.handles.map((h) => handleScreen(s, h));
  const restVertices = s.vertices;

  // Drag the right-hand pin up by 100 px.
  const [x0, y0] = before[2];
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  const steps = 10;
  for (let i = 1; i <= steps; i++) {
    await page.mouse.move(x0, y0 - (100 * i) / steps);
    await frames(1);
  }
  await page.mouse.up();
  await frames(3);
  s = await state();
  assert.equal(s.error, null);
  assert.equal(s.handles.length, 3);

  const after = s.handles.map((h) => handleScreen(s, h));
  const follow = dist2(after[2], [x0, y0 - 100]);
  console.log(`# dragged pin ends ${follow.toFixed(3)} px from the mouse; solve ${s.solve_ms} ms`);
  assert.ok(follow <= 2, `the pin followed the mouse: ${after[2]} vs ${[x0, y0 - 100]}`);
  for (const k of [0, 1]) {
    assert.ok(dist2(after[k], before[k]) <= 2, `pin ${k} stayed: ${after[k]} vs ${before[k]}`);
  }
  const moved = Math.max(...s.vertices.map((p, i) => dist2(p, restVertices[i])));
  const diag = bboxDiagonal(s.rest);
  assert.ok(moved > 0.05 * diag, `the mesh deformed (max displacement ${moved})`);

  // The same handles through the CLI.
  assert.ok(fs.existsSync(arapBin), `no CLI at ${arapBin} (set ARAP_BIN; cargo build --release -p arap-cli)`);
  const handlesPath = path.join(workDir, 'handles.json');
  const outPath = path.join(workDir, 'out.obj');
  fs.writeFileSync(handlesPath, JSON.stringify({ handles: s.handles }, null, 1));
  execFileSync(arapBin, ['deform', objPath, '--handles', handlesPath, '-o', outPath], { stdio: 'inherit' });
  const cli = readObjVertices(fs.readFileSync(outPath, 'utf8'));
  assert.equal(cli.length, s.vertices.length);
  const worst = Math.max(...cli.map((p, i) => dist2(p, s.vertices[i])));
  console.log(`# editor vs CLI: max vertex difference ${worst.toExponential(2)} (diagonal ${diag.toFixed(3)})`);
  assert.ok(worst <= 1e-6 * diag, `editor and CLI agree: ${worst} > 1e-6 * ${diag}`);

  await screenshotNotBlank('dragged.png');
});

test('three bad files in a row each show an error and keep the work; then a good file loads', async () => {
  const s0 = await state();
  const png = fs.readFileSync(path.join(root, 'assets', 'character.png'));
  const bad = [
    ['broken.obj', 'v 0 0 0\nv 1 0 0\nf 1 2 3\n'],
    ['garbage.obj', Buffer.from(Array.from({ length: 2048 }, (_, i) => (i * 7919 + 13) % 256))],
    ['truncated.png', png.subarray(0, Math.floor(png.length / 3))],
  ];
  for (const [name, contents] of bad) {
    await dropFile(name, contents);
    const s = await waitState((s) => s.error !== null && s.error.includes(name) && !s.busy, `the error for ${name}`);
    console.log(`# error shown: ${s.error}`);
    assert.equal(s.vertices.length, s0.vertices.length, `${name} replaced the mesh`);
    assert.equal(s.handles.length, s0.handles.length, `${name} lost the pins`);
    assert.ok(!h.consoleLines.some((l) => /panicked|pageerror/.test(l)), h.consoleLines.join('\n'));
  }
  // A good file after the bad ones: it loads, and pinning and dragging work.
  await dropFile('good.obj', gridObj(9, 3, 4, 1));
  await waitState((s) => s.error === null && !s.busy && s.vertices.length === 27, 'the good mesh');
  // Let the view settle on the new mesh before reading screen positions.
  await frames(5);
  const s = await state();
  const [a, b] = [s.screen_vertices[0], s.screen_vertices[8]];
  await page.mouse.click(a[0], a[1]);
  await page.mouse.move(b[0], b[1]);
  await page.mouse.down();
  for (let k = 1; k <= 5; k++) await page.mouse.move(b[0], b[1] - 10 * k);
  await page.mouse.up();
  // The last move reaches the app within a frame or two: wait for it.
  const moved = await waitState(
    (s) => s.handles.length === 2 && !s.busy && Math.abs(s.screen_vertices[8][1] - (b[1] - 50)) < 2,
    'the good mesh following the drag',
    10_000,
  );
  assert.equal(moved.error, null);
});

test('drop a picture: its opaque region becomes a textured mesh', async () => {
  const png = fs.readFileSync(path.join(root, 'assets', 'character.png'));
  await dropFile('character.png', png);
  const s = await waitState((s) => s.error === null && !s.busy && s.handles.length === 0 && s.vertices.length > 100, 'the picture mesh');
  console.log(`# character.png meshed: ${s.vertices.length} vertices, ${s.triangles.length} triangles`);
  await frames(3);
  await screenshotNotBlank('picture.png');
});

test('box selection moves several pins; undo, redo, Alt-click removal, OBJ export', async () => {
  const cols = 21;
  const rows = 5;
  const objText = gridObj(cols, rows, 4, 0.8);
  await dropFile('small.obj', objText);
  let s = await waitState((s) => s.vertices.length === cols * rows && !s.busy && s.handles.length === 0, 'the mesh');
  await frames(2);
  s = await state();
  const mid = Math.floor(rows / 2);
  const picks = [mid * cols, mid * cols + 10, mid * cols + cols - 1];
  for (const [n, v] of picks.entries()) {
    const [x, y] = s.screen_vertices[v];
    await page.mouse.click(x, y);
    s = await waitState((s) => s.handles.length === n + 1, `pin ${n + 1}`);
  }
  const at = (s, k) => handleScreen(s, s.handles[k]);
  const p = [0, 1, 2].map((k) => at(s, k));

  // Shift-drag a box around the middle and right pins, then drag the middle one.
  await page.keyboard.down('Shift');
  await page.mouse.move(p[1][0] - 30, p[1][1] - 60);
  await page.mouse.down();
  await page.mouse.move(p[2][0] + 20, p[2][1] + 60, { steps: 5 });
  await page.mouse.up();
  await page.keyboard.up('Shift');
  await frames(2);
  await page.mouse.move(p[1][0], p[1][1]);
  await page.mouse.down();
  await page.mouse.move(p[1][0], p[1][1] + 60, { steps: 6 });
  await page.mouse.up();
  await frames(3);
  s = await state();
  const q = [0, 1, 2].map((k) => at(s, k));
  assert.ok(dist2(q[0], p[0]) <= 2, 'the unselected pin stayed');
  assert.ok(dist2(q[1], [p[1][0], p[1][1] + 60]) <= 2, `the grabbed pin moved: ${q[1]}`);
  assert.ok(dist2(q[2], [p[2][0], p[2][1] + 60]) <= 2, `the other selected pin moved with it: ${q[2]}`);

  // Ctrl+Z undoes the move, Ctrl+Shift+Z redoes it.
  await page.keyboard.press('Control+z');
  s = await waitState((s) => dist2(at(s, 2), p[2]) <= 2, 'undo');
  await page.keyboard.press('Control+Shift+z');
  s = await waitState((s) => dist2(at(s, 2), [p[2][0], p[2][1] + 60]) <= 2, 'redo');

  // Alt-click removes a pin (right-click opens its menu).
  await page.keyboard.down('Alt');
  await page.mouse.click(q[0][0], q[0][1]);
  await page.keyboard.up('Alt');
  s = await waitState((s) => s.handles.length === 2, 'the Alt-click removal');

  // Ctrl+S downloads the deformed mesh.
  const download = page.waitForEvent('download', { timeout: 30_000 });
  await page.keyboard.press('Control+s');
  const file = await (await download).path();
  const exported = readObjVertices(fs.readFileSync(file, 'utf8'));
  assert.equal(exported.length, s.vertices.length);
  const worst = Math.max(...exported.map((v, i) => dist2(v, s.vertices[i])));
  assert.ok(worst < 1e-9, `the export holds the deformed vertices (${worst})`);
});

test('touch: a tap adds a pin, one finger drags it, two fingers zoom', async () => {
  const cols = 21;
  const rows = 5;
  await dropFile('touch.obj', gridObj(cols, rows, 4, 0.8));
  let s = await waitState((s) => s.vertices.length === cols * rows && !s.busy && s.handles.length === 0, 'the mesh');
  await frames(2);
  s = await state();
  const cdp = await h.context.newCDPSession(page);
  const touch = async (type, points) => {
    await cdp.send('Input.dispatchTouchEvent', {
      type,
      touchPoints: points.map(([x, y], id) => ({ x, y, id })),
    });
    await frames(1);
  };
  const v = Math.floor(rows / 2) * cols + cols - 1;
  const [x, y] = s.screen_vertices[v];
  await touch('touchStart', [[x, y]]);
  await touch('touchEnd', []);
  s = await waitState((s) => s.handles.length === 1, 'a pin from a tap');
  assert.equal(s.handles[0].vertex, v);

  await touch('touchStart', [[x, y]]);
  for (let i = 1; i <= 6; i++) await touch('touchMove', [[x, y - 10 * i]]);
  await touch('touchEnd', []);
  s = await waitState((s) => !s.busy, 'the drag');
  const moved = handleScreen(s, s.handles[0]);
  assert.ok(dist2(moved, [x, y - 60]) <= 2, `one finger dragged the pin: ${moved} vs ${[x, y - 60]}`);

  const span = (s) => dist2(s.screen_vertices[0], s.screen_vertices[cols - 1]);
  const before = span(s);
  const [cx, cy] = [640, 420];
  await touch('touchStart', [[cx - 50, cy], [cx + 50, cy]]);
  for (let i = 1; i <= 6; i++) await touch('touchMove', [[cx - 50 - 15 * i, cy], [cx + 50 + 15 * i, cy]]);
  await touch('touchEnd', []);
  await frames(2);
  s = await state();
  const ratio = span(s) / before;
  console.log(`# pinch zoomed by ${ratio.toFixed(2)} (fingers spread 100 -> 280 px)`);
  assert.ok(ratio > 1.5, `two fingers zoomed in (${ratio})`);
  assert.equal(s.handles.length, 1, 'a pinch adds no pin');
  await cdp.detach();
});

test('frame time while dragging a 10k-vertex mesh', async () => {
  const cols = 125;
  const rows = 80;
  await dropFile('grid10k.obj', gridObj(cols, rows, 12.5, 8));
  let s = await waitState((s) => s.vertices.length === cols * rows && !s.busy, 'the 10k mesh', 120_000);
  await frames(2);
  s = await state();
  const mid = Math.floor(rows / 2);
  const picks = [mid * cols, mid * cols + cols - 1];
  for (const [n, v] of picks.entries()) {
    const [x, y] = s.screen_vertices[v];
    await page.mouse.click(x, y);
    s = await waitState((s) => s.handles.length === n + 1 && !s.busy, `pin ${n + 1}`, 120_000);
  }
  const [x0, y0] = handleScreen(s, s.handles[1]);
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  await frames(2);
  // Record every animation frame while the mouse moves.
  await page.evaluate(() => {
    globalThis.__frameTimes = [];
    globalThis.__recording = true;
    const tick = (t) => {
      globalThis.__frameTimes.push(t);
      if (globalThis.__recording) requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  });
  const moves = 60;
  const solves = [];
  const cpu = [];
  const start = Date.now();
  for (let i = 1; i <= moves; i++) {
    const a = (i / moves) * Math.PI;
    await page.mouse.move(x0 - 150 * (1 - Math.cos(a)), y0 - 150 * Math.sin(a));
    await frames(1);
    if (i % 5 === 0) {
      const now = await state();
      solves.push(now.solve_ms);
      cpu.push(now.frame_ms);
    }
  }
  const wall = Date.now() - start;
  const times = await page.evaluate(() => {
    globalThis.__recording = false;
    return globalThis.__frameTimes;
  });
  await page.mouse.up();
  await frames(2);
  s = await state();
  assert.equal(s.error, null);
  const intervals = times.slice(1).map((t, i) => t - times[i]).sort((a, b) => a - b);
  const mean = intervals.reduce((a, b) => a + b, 0) / intervals.length;
  const p50 = intervals[Math.floor(intervals.length / 2)];
  const p95 = intervals[Math.floor(intervals.length * 0.95)];
  const avg = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
  const solveMean = avg(solves);
  const cpuMean = avg(cpu);
  const hookMs = await page.evaluate(() => {
    const t = performance.now();
    for (let i = 0; i < 10; i++) globalThis.arapState();
    return (performance.now() - t) / 10;
  });
  console.log(
    `# 10k-vertex drag (${s.vertices.length} vertices, ${s.triangles.length} triangles): ` +
      `frame interval mean ${mean.toFixed(1)} ms, median ${p50.toFixed(1)} ms, p95 ${p95.toFixed(1)} ms ` +
      `over ${intervals.length} frames (SwiftShader); app CPU per frame ${cpuMean.toFixed(1)} ms ` +
      `(solve ${solveMean.toFixed(2)} ms); arapState() ${hookMs.toFixed(1)} ms; ${moves} moves in ${wall} ms`,
  );
  const after = handleScreen(s, s.handles[1]);
  assert.ok(dist2(after, [x0 - 300, y0]) <= 2, `the pin followed the mouse: ${after}`);
  await screenshotNotBlank('grid10k.png');
});

test('from a drop until its document opens, the editor is busy, never ready on the old one', async () => {
  const stats = async () => JSON.parse(await page.evaluate(() => globalThis.arapStats()));
  // A small OBJ (opened on the page) and a 10k one (prepared in the worker).
  for (const [name, cols, rows] of [
    ['busy-small.obj', 7, 5],
    ['busy-big.obj', 100, 100],
  ]) {
    const old = await stats();
    assert.ok(old.ready && old.vertices !== cols * rows, `ready before the drop (${JSON.stringify(old)})`);
    await dropFile(name, gridObj(cols, rows, 8, 8));
    // The drop event is handled in the editor's next frame.
    await frames(2);
    const seen = [];
    for (let t = 0; ; t++) {
      const s = await stats();
      seen.push(`${s.vertices}${s.ready ? ' ready' : ' busy'}`);
      assert.ok(!(s.ready && s.vertices === old.vertices), `${name}: ready on the old document: ${seen.join(', ')}`);
      if (s.ready && s.vertices === cols * rows) break;
      assert.ok(t < 1200, `${name} opened: ${seen.slice(-5).join(', ')}`);
      await frames(1);
    }
    console.log(`# ${name}: ${seen.slice(0, 4).join(', ')} ... ${seen.length} frames to open`);
  }
});
