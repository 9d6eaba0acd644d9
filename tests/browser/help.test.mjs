// Browser test of the list of controls: `?` and F1 show and hide it (the
// automation hook's `help` says whether it is shown), it is drawn over the
// canvas, and the keys it lists keep working while it is open.
//
//   ARAP_DIST=dist node --test tests/browser/help.test.mjs

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch } from './harness.mjs';

let h;

before(async () => {
  h = await launch();
  await h.page.goto(h.baseUrl);
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  await h.waitState((s) => s.frames > 2 && s.vertices.length > 0 && !s.busy, 'the first frames');
});

after(async () => {
  if (h?.consoleLines.some((l) => /panicked|pageerror/.test(l))) {
    console.log(h.consoleLines.join('\n'));
  }
  await h?.close();
});

/** How many pixels differ between two decoded screenshots of the same size. */
function changedPixels(a, b) {
  assert.equal(a.pixels.length, b.pixels.length);
  let changed = 0;
  for (let i = 0; i < a.pixels.length; i += a.channels) {
    const d = Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) + Math.abs(a.pixels[i + 2] - b.pixels[i + 2]);
    if (d > 30) changed++;
  }
  return changed;
}

test('? shows the list of controls over the canvas and F1 hides it', async () => {
  assert.equal((await h.state()).help, false, 'hidden at start');
  // A click on empty canvas (near the top-left corner, away from the
  // figure) gives the page the keyboard, as a person's first click would.
  await h.page.mouse.click(20, 60);
  await h.frames(5);
  const before = await h.screenshot('help-closed.png');
  await h.page.keyboard.press('?');
  const open = await h.waitState((s) => s.help === true, 'the list of controls after ?', 10_000);
  assert.equal(open.error, null);
  await h.frames(3);
  const shown = await h.screenshot('help-open.png');
  const changed = changedPixels(before, shown);
  assert.ok(changed > 0.05 * shown.width * shown.height, `the window is drawn over the canvas (${changed} pixels changed)`);

  // Keys keep working with the list open: W hides the wireframe.
  await h.page.keyboard.press('w');
  await h.frames(3);
  assert.equal((await h.state()).help, true, 'W does not close the list');

  await h.page.keyboard.press('F1');
  await h.waitState((s) => s.help === false, 'the list hidden after F1', 10_000);
  await h.page.keyboard.press('F1');
  await h.waitState((s) => s.help === true, 'the list shown again after F1', 10_000);
  await h.page.keyboard.press('?');
  await h.waitState((s) => s.help === false, 'the list hidden after ?', 10_000);
});
