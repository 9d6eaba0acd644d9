// Browser test of the pin kinds, the solver's modes, the starch brush and the
// distortion view, on the real bundle (see harness.mjs):
//
//   ARAP_DIST=dist node --test tests/browser/pins.test.mjs
//
// On a 21 x 6 grid it pins both ends, makes the right one an advanced pin
// (key A) and turns it with its ring by a measured angle, scales it with
// Shift, undoes, switches modes (key M), paints starch across the middle
// (key S, then a drag) and reads the flipped-triangle count, each checked
// against the state hook rather than "no crash".

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { gridObj, launch } from './harness.mjs';

let h;
let page;
const state = () => h.state();
const waitState = (pred, what, timeout) => h.waitState(pred, what, timeout);

const COLS = 21;
const ROWS = 6;
const LEFT = 2 * COLS; // left end, third row
const RIGHT = 2 * COLS + COLS - 1; // right end, same row
/** The ring's radius in CSS px (`pick::RING_RADIUS`). */
const RING = 34;

/** The mean angle (radians, counter-clockwise in mesh coordinates) by which the edges at `v` turned from rest. */
function turnAt(s, v) {
  const neighbours = new Set();
  for (const t of s.triangles) {
    if (t.includes(v)) for (const w of t) if (w !== v) neighbours.add(w);
  }
  let sum = 0;
  for (const w of neighbours) {
    const r = [s.rest[w][0] - s.rest[v][0], s.rest[w][1] - s.rest[v][1]];
    const d = [s.vertices[w][0] - s.vertices[v][0], s.vertices[w][1] - s.vertices[v][1]];
    sum += Math.atan2(r[0] * d[1] - r[1] * d[0], r[0] * d[0] + r[1] * d[1]);
  }
  return sum / neighbours.size;
}

/** Triangles whose signed area has the opposite sign of their rest area (or is zero). */
function flipped(s) {
  const area = (p, [a, b, c]) => (p[b][0] - p[a][0]) * (p[c][1] - p[a][1]) - (p[b][1] - p[a][1]) * (p[c][0] - p[a][0]);
  return s.triangles.filter((t) => area(s.vertices, t) * Math.sign(area(s.rest, t)) <= 0).length;
}

/** Drags the mouse along the circle of radius `r` about `c` from angle `a0` to `a1` (screen angles, counter-clockwise as seen). */
async function dragArc(c, r, a0, a1, steps = 24) {
  const at = (a) => [c[0] + r * Math.cos(a), c[1] - r * Math.sin(a)];
  await page.mouse.move(...at(a0));
  await page.mouse.down();
  for (let k = 1; k <= steps; k++) await page.mouse.move(...at(a0 + ((a1 - a0) * k) / steps));
  await page.mouse.up();
}

const settled = (pred = () => true) => waitState((s) => !s.busy && pred(s), 'the editor to settle');
const maxMove = (a, b) => Math.max(...a.map((p, i) => Math.hypot(p[0] - b[i][0], p[1] - b[i][1])));

before(async () => {
  h = await launch();
  page = h.page;
  await page.goto(h.baseUrl);
  await page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const first = await waitState((s) => s.frames > 0 && s.vertices.length > 0 && !s.busy, 'the first frame');
  assert.equal(first.wireframe, false, 'the default character (a picture) opens without its wireframe');
  await h.dropFile('bar.obj', gridObj(COLS, ROWS, 10, 2.5));
  const grid = await waitState((s) => s.rest.length === COLS * ROWS && s.handles.length === 0 && !s.busy, 'the grid');
  assert.equal(grid.wireframe, true, 'an untextured mesh opens with its wireframe');
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) console.log(h.consoleLines.join('\n'));
  await h?.close();
});

/** Blue less red, averaged over the 5 x 5 pixels of a canvas screenshot around `at`. */
async function blueness(name, at) {
  const { width, channels, pixels } = await h.screenshot(name);
  let sum = 0;
  for (let dy = -2; dy <= 2; dy++) {
    for (let dx = -2; dx <= 2; dx++) {
      const i = channels * ((Math.round(at[1]) + dy) * width + Math.round(at[0]) + dx);
      sum += pixels[i + 2] - pixels[i];
    }
  }
  return sum / 25;
}

test('hover, kinds, a ring turn and scale, undo, modes, starch and the flipped count', async () => {
  let s = await state();
  assert.equal(s.mode, 'normal');
  // Hover over a vertex: the point a click would pin is reported.
  await page.mouse.move(...s.screen_vertices[LEFT]);
  s = await waitState((s) => s.hovered !== null, 'a hover');
  assert.deepEqual(s.hovered, { vertex: LEFT });

  for (const v of [LEFT, RIGHT]) {
    const [x, y] = (await state()).screen_vertices[v];
    await page.mouse.click(x, y);
  }
  s = await settled((s) => s.handles.length === 2);
  assert.deepEqual(s.handles.map((p) => p.vertex), [LEFT, RIGHT]);
  assert.ok(s.handles.every((p) => p.kind === 'position'));
  assert.deepEqual(s.selected, [1], 'the pin just added is selected');
  await page.mouse.move(...s.screen_vertices[RIGHT]);
  s = await waitState((s) => s.hovered?.pin !== undefined, 'the pin hovered');
  assert.deepEqual(s.hovered, { pin: 1 });

  // Key A: the selected pin becomes an advanced pin.
  await page.keyboard.press('a');
  s = await settled((s) => s.handles[1].kind === 'advanced');
  assert.equal(s.handles[0].kind, 'position', 'only the selected pin changed');
  const rest = s.vertices.map((p) => [...p]);

  // Turn it with its ring by 60 degrees counter-clockwise.
  const c = s.screen_vertices[RIGHT];
  await page.mouse.move(c[0] + RING, c[1]);
  s = await waitState((s) => s.hovered?.ring === 1, 'the ring hovered');
  const angle = Math.PI / 3;
  await dragArc(c, RING, 0, angle);
  s = await settled((s) => Math.abs(s.handles[1].rotation) > 0.1);
  assert.ok(Math.abs(s.handles[1].rotation - angle) < 0.03, `rotation ${s.handles[1].rotation}, dragged ${angle}`);
  assert.ok(Math.abs(s.handles[1].scale - 1) < 1e-9, 'turning does not scale');
  assert.ok(Math.hypot(s.handles[1].position[0] - 10, s.handles[1].position[1] - 1) < 1e-9, 'the pin stays put');
  const turned = turnAt(s, RIGHT);
  assert.ok(Math.abs(turned - angle) < 0.15, `the edges at the pin turned by ${turned}`);
  assert.ok(maxMove(s.vertices, rest) > 0.1, 'the mesh moved');
  const afterTurn = s.vertices.map((p) => [...p]);

  // Shift + ring: scale up by moving outwards.
  await page.keyboard.down('Shift');
  await page.mouse.move(c[0] + RING * Math.cos(angle), c[1] - RING * Math.sin(angle));
  await page.mouse.down();
  for (let k = 1; k <= 10; k++) {
    const r = RING * (1 + (0.5 * k) / 10);
    await page.mouse.move(c[0] + r * Math.cos(angle), c[1] - r * Math.sin(angle));
  }
  await page.mouse.up();
  await page.keyboard.up('Shift');
  s = await settled((s) => s.handles[1].scale > 1.2);
  assert.ok(Math.abs(s.handles[1].scale - 1.5) < 0.05, `scale ${s.handles[1].scale}`);
  assert.ok(Math.abs(s.handles[1].rotation - angle) < 0.03, 'scaling does not turn');

  // Undo the scale: back to the turned pose exactly.
  await page.keyboard.press('Control+z');
  s = await settled((s) => s.handles[1].scale === 1);
  assert.ok(maxMove(s.vertices, afterTurn) < 1e-6, 'undo restores the turned pose');

  // Modes: Normal -> Rigid -> Distort -> Normal, each a different pose
  // (the turn strains the bar), back to the same one.
  const poses = {};
  for (const mode of ['rigid', 'distort', 'normal']) {
    await page.keyboard.press('m');
    s = await settled((s) => s.mode === mode);
    poses[mode] = s.vertices.map((p) => [...p]);
  }
  assert.ok(maxMove(poses.rigid, afterTurn) > 1e-4, 'rigid differs from normal');
  assert.ok(maxMove(poses.distort, afterTurn) > 1e-4, 'distort differs from normal');
  assert.ok(maxMove(poses.normal, afterTurn) < 1e-9, 'normal again gives the normal pose');

  // Starch: key S, then a stroke across the middle of the bar.
  await page.keyboard.press('s');
  s = await waitState((s) => s.tool === 'starch', 'the starch tool');
  assert.equal(s.starch.vertices, 0);
  const mid = COLS * 2 + 10;
  const [mx, my] = s.screen_vertices[mid];
  await page.mouse.move(mx - 40, my);
  await page.mouse.down();
  for (let k = 1; k <= 8; k++) await page.mouse.move(mx - 40 + 10 * k, my);
  await page.mouse.up();
  s = await settled((s) => s.starch.vertices > 0);
  assert.ok(s.starch.max > 0.5 && s.starch.max <= 1, `starch max ${s.starch.max}`);
  assert.equal(s.handles.length, 2, 'painting adds no pin');
  assert.ok(maxMove(s.vertices, afterTurn) > 1e-4, 'the starched middle bends differently');
  // The tint shows where the starch is (blue over the flat fill), drawn by
  // the GPU: bluer there than at the same vertex once the stroke is undone.
  await page.mouse.move(mx, 4);
  await h.frames(3);
  const tinted = await blueness('starched.png', s.screen_vertices[mid]);
  const { tint } = JSON.parse(await page.evaluate(() => globalThis.arapStats()));
  assert.equal(tint, 'gpu', `the tint on the GPU (${tint})`);
  await page.keyboard.press('Control+z');
  s = await settled((s) => s.starch.vertices === 0);
  assert.ok(maxMove(s.vertices, afterTurn) < 1e-6, 'undo takes the starch back');
  await h.frames(3);
  const plain = await blueness('unstarched.png', s.screen_vertices[mid]);
  console.log(`# starch tint: blue less red ${tinted.toFixed(0)} painted, ${plain.toFixed(0)} undone`);
  assert.ok(tinted > plain + 40, `the starch tint shows (${tinted.toFixed(0)} against ${plain.toFixed(0)})`);
  await page.keyboard.press('s');
  await waitState((s) => s.tool === 'pins', 'the pin tool');

  // Fold the bar: turn the advanced pin most of a turn more, with the
  // distortion view on; the flipped count is the signed areas' count.
  await page.keyboard.press('d');
  s = await settled((s) => s.distortion_view);
  await dragArc(s.screen_vertices[RIGHT], RING, angle, angle + 2.5, 40);
  s = await settled((s) => s.handles[1].rotation > angle + 2);
  assert.equal(s.inverted, flipped(s), 'the flipped count agrees with the signed areas');
  const stats = JSON.parse(await page.evaluate(() => globalThis.arapStats()));
  assert.equal(stats.inverted, s.inverted, 'arapStats() has the same count');
  assert.equal(stats.mode, 'normal');
  assert.deepEqual([stats.vertices, stats.pins, stats.ready], [COLS * ROWS, 2, true]);
  console.log(`# after a ${(s.handles[1].rotation * 180 / Math.PI).toFixed(0)} degree turn: ${s.inverted} flipped triangles`);
  await h.screenshot('pins-distortion.png');
});
