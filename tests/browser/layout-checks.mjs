// The layout checks shared by the browser test (layout.test.mjs) and the
// native Xvfb test (tests/native/smoke.sh): a layout is the JSON of
// `arap_editor::Layout` (`arapLayout()` on the web, `ARAP_LAYOUT_REPORT`
// natively), rectangles as [left, top, width, height]. Not a test file itself.

import assert from 'node:assert/strict';

/** Panels may share an edge; more than this (CSS px) either way is an overlap. */
export const EDGE = 1;
/** Fingertip-sized controls (the editor's compact layout makes them 40 px). */
export const TOUCH = 40;

export const right = (r) => r[0] + r[2];
export const bottom = (r) => r[1] + r[3];
export const overlap = (a, b) =>
  Math.min(right(a), right(b)) - Math.max(a[0], b[0]) > EDGE && Math.min(bottom(a), bottom(b)) - Math.max(a[1], b[1]) > EDGE;

/**
 * Asserts that `layout` fills a `width` x `height` window, no docked panel
 * overlaps another, no panel or card is cut off, and the canvas has at least
 * 60 % of the window; returns the canvas's share.
 */
export function checkFits(layout, width, height, where) {
  assert.deepEqual(layout.window, [0, 0, width, height], `${where}: the editor fills the window`);
  const panels = Object.entries(layout.panels);
  const names = panels.map(([n]) => n);
  for (const needed of ['toolbar', 'status', 'canvas']) assert.ok(names.includes(needed), `${where}: no ${needed} in ${names}`);
  for (const [name, r] of [...panels, ...Object.entries(layout.overlays)]) {
    assert.ok(r[0] >= -EDGE && r[1] >= -EDGE, `${where}: ${name} ${r} starts off screen`);
    assert.ok(right(r) <= width + EDGE, `${where}: ${name} ${r} is cut off at the right edge`);
    assert.ok(bottom(r) <= height + EDGE, `${where}: ${name} ${r} is cut off at the bottom edge`);
  }
  for (let i = 0; i < panels.length; i++) {
    for (let j = i + 1; j < panels.length; j++) {
      assert.ok(!overlap(panels[i][1], panels[j][1]), `${where}: ${panels[i][0]} ${panels[i][1]} overlaps ${panels[j][0]} ${panels[j][1]}`);
    }
  }
  const canvas = layout.panels.canvas;
  const share = (canvas[2] * canvas[3]) / (width * height);
  assert.ok(share >= 0.6, `${where}: the canvas has ${(100 * share).toFixed(0)} % of the window`);
  return share;
}

