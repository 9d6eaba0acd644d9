// A 100k-vertex OBJ dropped on the page: its solver is built in a Web
// Worker, so the page keeps drawing (the longest frame gap is printed and
// held to MAX_GAP_MS), the progress shows, and the open document stays
// usable (its pin is dragged meanwhile). Then the big mesh is pinned and
// dragged, with the median `drag_frame_ms` of `arapStats()` (the editor's
// time for a frame that solved) printed. A bad big OBJ
// keeps the document; Escape cancels a preparation and keeps it too.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch, gridObj, handlePoint, dist2 } from './harness.mjs';

let h;
/**
 * The longest the page may go without drawing a frame while a 100k mesh
 * loads. The target is 250 ms; what is left on the page's thread is
 * one frame per stage of the open (the longest: reading the OBJ, about
 * 0.3 s, and decoding the worker's snapshot, about 0.27 s in wasm) and the
 * first frames of the 100k document, which on this host's software WebGL
 * (SwiftShader) cost 0.2-0.5 s each to draw whatever the editor does
 * (docs/performance.md). Measured 367 ms on a loaded host, 517 ms with a
 * build beside it: this bound holds with such noise and catches a return of
 * a whole-second step to the page.
 */
const MAX_GAP_MS = 1000;
const [COLS, ROWS] = [400, 250];

before(async () => {
  h = await launch();
  await h.page.goto(h.baseUrl);
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
});

after(async () => {
  if (h?.consoleLines.some((l) => /pageerror|panicked/.test(l))) console.log(h.consoleLines.join('\n'));
  await h?.close();
});

const stats = async () => JSON.parse(await h.page.evaluate(() => globalThis.arapStats()));

/** Polls `arapStats()` once per frame until `pred` holds. */
async function waitStats(pred, what, timeout = 180_000) {
  const start = Date.now();
  for (;;) {
    const s = await stats();
    if (pred(s)) return s;
    if (Date.now() - start > timeout) throw new Error(`timed out waiting for ${what}: ${JSON.stringify(s)}`);
    await h.frames(1);
  }
}

test('a 100k-vertex OBJ is prepared in a worker while the page keeps drawing', async () => {
  const { page } = h;
  let s = await h.waitState((s) => !s.busy && s.handles.length > 0, 'the start-up document', 120_000);
  const startup = s.vertices.length;
  const obj = gridObj(COLS, ROWS, 16, 10);

  await h.watchFrames();
  const t0 = Date.now();
  await h.dropFile('grid100k.obj', obj);
  const preparing = await waitStats((s) => s.progress !== null, 'the progress bar', 30_000);
  assert.equal(preparing.ready, false);
  assert.equal(preparing.vertices, startup, 'the open document stays while the big one is prepared');

  // The open document can still be dragged.
  s = await h.state();
  const pin = handlePoint(s.screen_vertices, s.triangles, s.handles[0]);
  const moved0 = s.vertices[s.handles[0].vertex ?? 0];
  await page.mouse.move(pin[0], pin[1]);
  await page.mouse.down();
  for (let i = 1; i <= 5; i++) {
    await page.mouse.move(pin[0] + 8 * i, pin[1] - 6 * i);
    await h.frames(1);
  }
  await page.mouse.up();
  await h.frames(2);
  s = await h.state();
  const during = await stats();
  assert.equal(s.vertices.length, startup);
  const pinNow = handlePoint(s.screen_vertices, s.triangles, s.handles[0]);
  assert.ok(dist2(pinNow, [pin[0] + 40, pin[1] - 30]) < 3, `the pin followed the mouse while preparing (${pinNow})`);
  assert.ok(during.progress !== null, `still preparing after the drag (${JSON.stringify(during)})`);
  void moved0;

  const ready = await waitStats((s) => s.vertices === COLS * ROWS && s.ready, 'the 100k mesh');
  const loadMs = Date.now() - t0;
  const gaps = await h.frameGaps();
  const workerLine = h.consoleLines.find((l) => /arap mesh worker: grid100k/.test(l)) ?? '(no worker line)';
  console.log(
    `# 100k OBJ (${ready.vertices} vertices): drop to ready ${loadMs} ms, largest frame gap ${gaps.max.toFixed(0)} ms ` +
      `over ${gaps.frames} frames; ${workerLine}`,
  );
  assert.equal(ready.error, null);
  assert.ok(gaps.max <= MAX_GAP_MS, `the page kept drawing: largest frame gap ${gaps.max.toFixed(0)} ms`);

  // Pin two vertices and drag one.
  await h.frames(3);
  s = await h.state();
  const mid = Math.floor(ROWS / 2) * COLS;
  for (const [n, v] of [mid, mid + COLS - 1].entries()) {
    const [x, y] = s.screen_vertices[v];
    await page.mouse.click(x, y);
    await waitStats((s) => s.pins === n + 1 && s.ready, `pin ${n + 1}`);
  }
  const [x0, y0] = s.screen_vertices[mid + COLS - 1];
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  const frameMs = [];
  const dragFrameMs = [];
  const solveMs = [];
  for (let i = 1; i <= 30; i++) {
    const a = (i / 30) * Math.PI;
    await page.mouse.move(x0 - 120 * (1 - Math.cos(a)), y0 - 120 * Math.sin(a));
    await h.frames(1);
    const now = await stats();
    if (now.frame_ms !== null) frameMs.push(now.frame_ms);
    if (now.drag_frame_ms !== null) dragFrameMs.push(now.drag_frame_ms);
    if (now.solve_ms !== null) solveMs.push(now.solve_ms);
  }
  await page.mouse.up();
  const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
  const after = await waitStats((s) => s.ready, 'the drag');
  console.log(
    `# 100k drag: median drag_frame_ms ${median(dragFrameMs).toFixed(1)} (solve_ms ${median(solveMs).toFixed(1)}, ` +
      `frame_ms ${median(frameMs).toFixed(1)} of every frame) over ${frameMs.length} frames`,
  );
  assert.ok(dragFrameMs.length > 0, 'the drag solved');
  assert.equal(after.error, null);
  assert.equal(after.pins, 2);
});

test('a bad big OBJ and a cancelled preparation keep the document', async () => {
  const { page } = h;
  const good = gridObj(COLS, ROWS, 16, 10);
  // Valid lines, then a face naming a vertex that does not exist.
  await h.dropFile('broken100k.obj', `${good}f 1 2 ${COLS * ROWS + 5}\n`);
  let s = await waitStats((s) => s.error !== null && s.ready, 'the error');
  console.log(`# bad 100k OBJ: ${s.error}`);
  assert.match(s.error, /broken100k\.obj/);
  assert.equal(s.vertices, COLS * ROWS, 'the document stays');
  assert.equal(s.pins, 2, 'with its pins');

  await h.dropFile('again100k.obj', gridObj(COLS, ROWS - 1, 16, 10));
  await waitStats((s) => s.progress !== null, 'the progress bar', 30_000);
  await page.keyboard.press('Escape');
  s = await waitStats((s) => s.ready, 'the cancel');
  assert.equal(s.progress, null);
  // Long enough for the cancelled job to have finished, were it running.
  await new Promise((r) => setTimeout(r, 2000));
  s = await stats();
  assert.equal(s.vertices, COLS * ROWS, 'the cancelled mesh never opens');
  assert.equal(s.pins, 2);
});
