// The native editor's layout check (run by smoke.sh): reads the layout the
// editor wrote to ARAP_LAYOUT_REPORT and applies the browser test's checks
// (tests/browser/layout-checks.mjs) for a window of the given size.
//
//   node tests/native/layout.mjs out/layout.json 1024 768

import assert from 'node:assert/strict';
import fs from 'node:fs';
import { checkFits, overlap } from '../browser/layout-checks.mjs';

const [file, width, height] = [process.argv[2], Number(process.argv[3]), Number(process.argv[4])];
const layout = JSON.parse(fs.readFileSync(file, 'utf8'));
const share = checkFits(layout, width, height, `native ${width}x${height}`);
assert.equal(layout.compact, false, 'a 1024 x 768 window gets the full layout');
assert.ok(layout.panels.toolbar[3] < 36, `the toolbar wraps (${layout.panels.toolbar[3]} px high)`);
assert.ok(layout.panels.timeline && layout.panels.timeline[3] < 75, 'the timeline shows one row of controls');
if (layout.overlays.welcome && layout.mesh) {
  assert.ok(!overlap(layout.overlays.welcome, layout.mesh), `the first-visit card ${layout.overlays.welcome} covers the character ${layout.mesh}`);
}
// Mesa's GL under Xvfb runs the editor's own fill program (gl_fill.rs).
assert.equal(layout.fill, 'gpu', `the fill drawn by the GPU (${layout.fill})`);
console.log(`smoke: layout at ${width} x ${height} fits (canvas ${(100 * share).toFixed(0)} %)`);
