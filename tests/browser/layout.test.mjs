// Browser test of the editor's layout at phone, tablet and desktop sizes:
// each size is a first visit in a fresh browser profile. From the page's own
// record of its panels (`globalThis.arapLayout()`) it checks that no panel
// overlaps another, nothing extends past the window's right or bottom edge,
// the canvas keeps at least 60 % of the window, the toolbars hold one row
// from 1024 px up, phones get the compact layout with fingertip-sized
// controls, and the first-visit card leaves the character uncovered. It saves
// a screenshot per size in tests/browser/out/. Then the newcomer's path:
// drag a pin of the default character in the first seconds and see it move.
//
//   ARAP_DIST=dist node --test tests/browser/layout.test.mjs

import { test } from 'node:test';
import assert from 'node:assert/strict';
import path from 'node:path';
import { dist2, handlePoint, launch, outDir } from './harness.mjs';
import { EDGE, TOUCH, bottom, checkFits, overlap, right } from './layout-checks.mjs';

const SIZES = [
  [390, 844],
  [844, 390],
  [1024, 768],
  [1280, 800],
  [1920, 1080],
];
/** Opens the page on a fresh profile at `width` x `height`; returns the harness. */
async function firstVisit(width, height) {
  const h = await launch();
  await h.page.setViewportSize({ width, height });
  await h.page.goto(h.baseUrl);
  await h.page.waitForFunction(() => typeof globalThis.arapLayout === 'function', null, { timeout: 60_000 });
  await h.waitState((s) => s.frames > 3 && !s.busy && s.vertices.length > 0, 'the first frames');
  await h.frames(5);
  return h;
}

async function layoutOf(h) {
  return JSON.parse(await h.page.evaluate(() => globalThis.arapLayout()));
}

for (const [width, height] of SIZES) {
  test(`layout at ${width} x ${height}: nothing overlaps or is cut off, the canvas has >= 60 %`, async () => {
    const h = await firstVisit(width, height);
    const where = `${width}x${height}`;
    try {
      const layout = await layoutOf(h);
      const share = checkFits(layout, width, height, where);
      const phone = width < 700 || height < 500;
      assert.equal(layout.compact, phone, `${where}: compact layout`);
      const { toolbar, timeline } = layout.panels;
      if (phone) {
        assert.ok(toolbar[3] >= TOUCH, `${where}: toolbar ${toolbar[3]} px high: controls too small for a finger`);
        assert.ok(toolbar[3] <= 2 * TOUCH + 20, `${where}: the toolbar wraps (${toolbar[3]} px high)`);
        assert.equal(timeline, undefined, `${where}: the timeline starts folded away`);
      } else {
        // One row of controls: about 25 px (two rows would be 45 or more).
        assert.ok(toolbar[3] < 36, `${where}: the toolbar wraps (${toolbar[3]} px high)`);
        assert.ok(timeline, `${where}: the timeline is shown`);
        // One row of controls plus the track: about 64 px.
        assert.ok(timeline[3] < 75, `${where}: the timeline's controls wrap (${timeline[3]} px high)`);
      }
      // The mesh is in the canvas, and the first-visit card does not cover it.
      const s = await h.state();
      assert.equal(s.welcome, true, `${where}: a first visit shows the card`);
      const { mesh, overlays } = layout;
      const canvas = layout.panels.canvas;
      assert.ok(mesh, `${where}: the mesh is shown`);
      assert.ok(
        mesh[0] >= canvas[0] - EDGE && mesh[1] >= canvas[1] - EDGE && right(mesh) <= right(canvas) + EDGE && bottom(mesh) <= bottom(canvas) + EDGE,
        `${where}: the mesh ${mesh} is not all inside the canvas ${canvas}`,
      );
      assert.ok(overlays.welcome, `${where}: the card is laid out`);
      assert.ok(!overlap(overlays.welcome, mesh), `${where}: the card ${overlays.welcome} covers the character ${mesh}`);
      await h.page.screenshot({ path: path.join(outDir, `layout-${where}.png`) });
      console.log(`# ${where}: canvas ${(100 * share).toFixed(0)} %, toolbar ${toolbar[3]} px, timeline ${timeline ? `${timeline[3]} px` : 'folded'}, card ${overlays.welcome.map((v) => v.toFixed(0))}`);

      // The list of controls fits the window too (a phone's included).
      await h.page.mouse.click(canvas[0] + 6, canvas[1] + 6);
      await h.page.keyboard.press('?');
      await h.waitState((s) => s.help === true, 'the list of controls', 10_000);
      await h.frames(4);
      const withHelp = await layoutOf(h);
      assert.ok(withHelp.overlays.help, `${where}: the list of controls is laid out`);
      checkFits(withHelp, width, height, `${where} with the list of controls`);
      await h.page.screenshot({ path: path.join(outDir, `layout-${where}-help.png`) });
    } finally {
      await h.close();
    }
  });
}

test('a newcomer drags a pin of the default character in the first seconds and it moves', async () => {
  const t0 = Date.now();
  const h = await firstVisit(1280, 800);
  try {
    const s0 = await h.state();
    assert.equal(s0.error, null);
    assert.ok(s0.picture, 'the default document is a picture (textured)');
    assert.ok(s0.handles.length >= 2 && s0.handles.length <= 3, `${s0.handles.length} pins placed`);
    // The last pin is the free hand; the others hold the feet.
    const pin = s0.handles.length - 1;
    const start = handlePoint(s0.screen_vertices, s0.triangles, s0.handles[pin]);
    const feet = s0.handles.slice(0, pin).map((p) => handlePoint(s0.screen_vertices, s0.triangles, p));
    await h.page.mouse.move(start[0], start[1]);
    await h.page.mouse.down();
    const steps = 8;
    for (let i = 1; i <= steps; i++) {
      await h.page.mouse.move(start[0] + (30 * i) / steps, start[1] - (90 * i) / steps);
      await h.frames(1);
    }
    await h.page.mouse.up();
    const s = await h.waitState((s) => !s.busy && s.solve_ms !== null, 'the solve after the drag');
    await h.frames(2);
    const s1 = await h.state();
    const seconds = (Date.now() - t0) / 1000;
    const now = handlePoint(s1.screen_vertices, s1.triangles, s1.handles[pin]);
    assert.equal(s1.handles.length, s0.handles.length, 'the drag moved a pin, it added none');
    assert.ok(dist2(now, [start[0] + 30, start[1] - 90]) < 3, `the hand is at ${now}, not under the pointer`);
    for (const [k, foot] of feet.entries()) {
      const after = handlePoint(s1.screen_vertices, s1.triangles, s1.handles[k]);
      assert.ok(dist2(after, foot) < 1, `foot ${k} moved from ${foot} to ${after}`);
    }
    // The body followed: many vertices moved, not just the pinned one.
    const moved = s1.screen_vertices.filter((p, i) => dist2(p, s0.screen_vertices[i]) > 2).length;
    assert.ok(moved > s.vertices.length / 20, `only ${moved} vertices moved`);
    await h.page.screenshot({ path: path.join(outDir, 'newcomer-drag.png') });
    console.log(`# newcomer: page open to pin dragged in ${seconds.toFixed(1)} s; ${moved} of ${s1.vertices.length} vertices moved`);
    assert.ok(seconds < 30, `the first drag took ${seconds.toFixed(1)} s from opening the page`);
  } finally {
    await h.close();
  }
});
