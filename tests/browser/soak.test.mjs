// The soak test: ARAP_SOAK_SECONDS (600 by default) of random use on a 10k
// mesh, from a fixed seed: pins added and dragged, undo and redo, starch
// strokes (half of them undone before their solver is back), mode changes,
// a picture dropped and remeshed at other densities, and files
// dropped, good and bad (an OBJ with a face past its vertices, a PNG that is
// not one, a text file). It checks that no page error or panic happens,
// that the wasm memory is flat after the first minute (it only grows, so a
// leak shows), and that the last autosave is restored by a reload.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch, gridObj, discPng, handlePoint } from './harness.mjs';

const SECONDS = Number(process.env.ARAP_SOAK_SECONDS ?? 600);
const [COLS, ROWS] = [125, 80];
let h;

before(async () => {
  h = await launch();
  await h.page.goto(h.baseUrl);
  await h.page.waitForFunction(() => typeof globalThis.arapStats === 'function', null, { timeout: 60_000 });
});

after(async () => {
  await h?.close();
});

const stats = async () => JSON.parse(await h.page.evaluate(() => globalThis.arapStats()));

async function idle(what, timeout = 120_000) {
  const start = Date.now();
  for (;;) {
    const s = await stats();
    if (s.ready) return s;
    if (Date.now() - start > timeout) throw new Error(`timed out waiting for ${what}: ${JSON.stringify(s)}`);
    await h.frames(1);
  }
}

/** A small fast PRNG (mulberry32), so that a failure can be replayed. */
function random(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

test(`soak: ${SECONDS} s of random pins, drags, undo, starch, modes, densities and drops`, async () => {
  const { page } = h;
  const rand = random(20261218);
  const pick = (xs) => xs[Math.floor(rand() * xs.length)];
  const grid = gridObj(COLS, ROWS, 12.5, 8);
  const good = () => h.dropFile('soak10k.obj', grid);
  await good();
  await idle('the 10k mesh');
  const counts = {};
  const memory = [];
  const start = Date.now();
  let firstMinute = null;
  let lastSample = 0;
  /** The mouse pressed at (x, y), moved by (dx, dy) over six frames, released. */
  const stroke = async (x, y, dx, dy) => {
    await page.mouse.move(x, y);
    await page.mouse.down();
    for (let i = 1; i <= 6; i++) {
      await page.mouse.move(x + (dx * i) / 6, y + (dy * i) / 6);
      await h.frames(1);
    }
    await page.mouse.up();
  };
  const actions = {
    async pin() {
      const s = await h.state();
      if (!s.screen_vertices.length) return;
      const [x, y] = pick(s.screen_vertices);
      await page.mouse.click(x, y);
    },
    async drag() {
      const s = await h.state();
      if (!s.handles.length) return actions.pin();
      const [x, y] = handlePoint(s.screen_vertices, s.triangles, pick(s.handles));
      const [dx, dy] = [(rand() - 0.5) * 160, (rand() - 0.5) * 160];
      await stroke(x, y, dx, dy);
    },
    async starch() {
      // A stroke with the starch brush (a 10k mesh is refactored in the
      // worker), half the time undone before the refactored solver is back.
      // The stroke stays on the canvas: a press on a panel's number field
      // would make it a text field, which then takes the S key.
      // Strokes go to the 10k OBJ only: on it the memory is flat after the
      // third (80 strokes measured), while a stroke on a denser picture
      // raises the high-water mark by four of its solvers (a read back),
      // which the soak's flatness bound, meant for leaks, would count
      // (CI: +50 MB once in 600 s, within the bound, but by chance).
      const s = await h.state();
      if (s.vertices.length !== COLS * ROWS) return;
      const layout = JSON.parse(await page.evaluate(() => globalThis.arapLayout()));
      const inside = ([x, y]) => (r) => r && x >= r[0] && y >= r[1] && x <= r[0] + r[2] && y <= r[1] + r[3];
      const free = (p) => inside(p)(layout.panels.canvas) && !Object.values(layout.overlays).some(inside(p));
      const [dx, dy] = [(rand() - 0.5) * 120, (rand() - 0.5) * 120];
      const starts = s.screen_vertices.filter(([x, y]) => free([x, y]) && free([x + dx, y + dy]));
      if (!starts.length) return;
      const [x, y] = pick(starts);
      await page.keyboard.press('s');
      await h.waitState((s) => s.tool === 'starch', 'the starch brush', 10_000);
      await stroke(x, y, dx, dy);
      if (rand() < 0.5) await page.keyboard.press('Control+z');
      await page.keyboard.press('s');
      await h.waitState((s) => s.tool === 'pins', 'the pin tool again', 10_000);
    },
    async undo() {
      await page.keyboard.press('Control+z');
    },
    async redo() {
      await page.keyboard.press('Control+Shift+z');
    },
    async mode() {
      await page.keyboard.press('m');
    },
    async density() {
      // A picture document's density: [ and ] remesh it (nothing happens
      // on an OBJ).
      await page.keyboard.press(pick(['[', ']']));
    },
    async picture() {
      await h.dropFile('disc.png', discPng(96 + Math.floor(rand() * 160)));
    },
    async goodObj() {
      await good();
    },
    async badObj() {
      await h.dropFile('broken.obj', `${gridObj(9, 3, 4, 1)}f 1 2 99\n`);
    },
    async badPng() {
      await h.dropFile('noise.png', Buffer.from(Array.from({ length: 300 }, () => Math.floor(rand() * 256))));
    },
    async textFile() {
      await h.dropFile('notes.txt', 'not a mesh');
    },
  };
  const weighted = [
    ...Array(6).fill('drag'),
    ...Array(4).fill('pin'),
    ...Array(3).fill('undo'),
    ...Array(2).fill('redo'),
    'starch',
    'starch',
    'mode',
    'density',
    'density',
    'picture',
    'goodObj',
    'badObj',
    'badPng',
    'textFile',
  ];
  while (Date.now() - start < SECONDS * 1000) {
    const name = pick(weighted);
    counts[name] = (counts[name] ?? 0) + 1;
    await actions[name]();
    await idle(name);
    const elapsed = (Date.now() - start) / 1000;
    if (elapsed - lastSample >= 15) {
      lastSample = elapsed;
      const s = await stats();
      memory.push([Math.round(elapsed), s.memory_bytes]);
      if (firstMinute === null && elapsed >= Math.min(60, SECONDS / 3)) firstMinute = s.memory_bytes;
    }
    const errors = h.consoleLines.filter((l) => /pageerror|panicked/.test(l));
    assert.deepEqual(errors, [], `no page error after ${name}`);
  }
  const end = await stats();
  const mb = (b) => (b / 1e6).toFixed(0);
  console.log(
    `# soak ${SECONDS} s: ${Object.values(counts).reduce((a, b) => a + b, 0)} actions ${JSON.stringify(counts)}; ` +
      `wasm memory (s, MB): ${memory.map(([t, b]) => `${t}:${mb(b)}`).join(' ')}`,
  );
  assert.ok(firstMinute !== null && end.memory_bytes !== undefined, 'memory was sampled');
  // The memory only grows; after the first minute it may grow once more
  // for a larger document, not steadily (a short run by hand, under two
  // minutes, has no steady state to hold it to).
  assert.ok(
    SECONDS < 120 ||
    end.memory_bytes <= Math.max(1.25 * firstMinute, firstMinute + 64e6),
    `wasm memory flat after the first minute: ${mb(firstMinute)} -> ${mb(end.memory_bytes)} MB`,
  );

  // The last autosave comes back on a reload.
  await good();
  // The drop is read asynchronously: wait for it to be taken up (the 10k
  // OBJ goes to the worker, so the editor is busy a while), then for the
  // new document itself.
  let taken = false;
  for (let t = 0; ; t++) {
    const now = await stats();
    taken ||= !now.ready;
    if (taken && now.ready && now.vertices === COLS * ROWS && now.pins === 0) break;
    assert.ok(t < 3000, `the last mesh opened (${JSON.stringify(now)})`);
    await h.frames(1);
  }
  await h.frames(3);
  for (const n of [1, 2]) {
    const s = await h.state();
    // Two vertices inside the grid (a click on a corner may fall just off it).
    const [x, y] = s.screen_vertices[Math.floor(ROWS / 2) * COLS + (n === 1 ? 20 : COLS - 20)];
    await page.mouse.click(x, y);
    for (let t = 0; (await stats()).pins < n; t++) {
      assert.ok(t < 600, `pin ${n} added`);
      await h.frames(1);
    }
  }
  await idle('the pins');
  const before = await stats();
  assert.equal(before.pins, 2);
  await page.waitForTimeout(2500);
  await page.reload();
  await page.waitForFunction(() => typeof globalThis.arapStats === 'function', null, { timeout: 60_000 });
  const restored = await (async () => {
    const t0 = Date.now();
    for (;;) {
      const now = await stats();
      if (now.ready && now.vertices === before.vertices && now.pins === before.pins) return now;
      if (Date.now() - t0 > 120_000) throw new Error(`the autosave did not come back: ${JSON.stringify(now)}`);
      await h.frames(1);
    }
  })();
  assert.equal(restored.error, null);
  console.log(`# soak: the reload restored ${restored.vertices} vertices and ${restored.pins} pins`);
});
