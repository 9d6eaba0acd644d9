// Browser test of the mask tool and photos of drawings in the web editor:
//
//   cargo xtask dist && ARAP_DIST=dist node --test tests/browser/mask.test.mjs
//
// The first-visit card's "Try a drawing" opens the bundled drawing with its
// background removed, drawn cut out of its paper (no light fringe along the
// mesh's edge), and so again when its autosave is restored by a reload.
// Then a photo of a drawing made in the page (two filled
// shapes that touch, on noisy paper with uneven light, encoded as JPEG by
// Chromium's canvas) is dropped: its silhouette is found (one part), a cut
// drawn with the mask tool separates the two (two parts, undo and redo),
// and pinning and dragging moves one part only. Each step watches the
// page's frames (requestAnimationFrame) for gaps. A panic's restart brings
// the photo back with its cut and pose. Last, the worker's times
// for 1000 x 1000 and 4000 x 3000 photos are printed with the largest gap.

import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { launch, handlePoint, dist2 } from './harness.mjs';

let h;
/** The longest the page may go without drawing a frame while the worker works. */
const MAX_GAP_MS = 250;

before(async () => {
  h = await launch();
});

after(async () => {
  if (h?.consoleLines.some((l) => /pageerror/.test(l))) console.log(h.consoleLines.join('\n'));
  await h?.close();
});

const watchFrames = () => h.watchFrames();
const frameGaps = () => h.frameGaps();

/**
 * Makes a `w` x `h` photo of a drawing in the page (paper with a light
 * gradient and noise, two dark shapes that touch at x = 0.5 w: two legs
 * drawn close together) and drops it on the canvas as `name` (JPEG).
 */
async function dropDrawingPhoto(name, w, hgt) {
  return h.page.evaluate(
    async ({ name, w, h }) => {
      const canvas = new OffscreenCanvas(w, h);
      const g = canvas.getContext('2d');
      const light = g.createLinearGradient(0, 0, w, h);
      light.addColorStop(0, 'rgb(246, 240, 226)');
      light.addColorStop(1, 'rgb(214, 206, 190)');
      g.fillStyle = light;
      g.fillRect(0, 0, w, h);
      g.fillStyle = 'rgb(48, 40, 70)';
      // Two upright ellipses whose sides touch in the middle (the legs).
      for (const cx of [0.5 - 0.14, 0.5 + 0.14]) {
        g.beginPath();
        g.ellipse(cx * w, 0.5 * h, 0.15 * w, 0.3 * h, 0, 0, 2 * Math.PI);
        g.fill();
      }
      // Paper grain: noise on every pixel, as a phone photo has.
      const image = g.getImageData(0, 0, w, h);
      let seed = 12345;
      for (let i = 0; i < image.data.length; i += 4) {
        seed = (seed * 1103515245 + 12345) & 0x7fffffff;
        const n = (seed % 13) - 6;
        for (let c = 0; c < 3; c++) image.data[i + c] = Math.max(0, Math.min(255, image.data[i + c] + n));
      }
      g.putImageData(image, 0, 0);
      const blob = await canvas.convertToBlob({ type: 'image/jpeg', quality: 0.9 });
      const dt = new DataTransfer();
      dt.items.add(new File([blob], name, { type: 'image/jpeg' }));
      const target = document.getElementById('arap-canvas');
      for (const type of ['dragenter', 'dragover', 'drop']) {
        target.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt }));
      }
      return blob.size;
    },
    { name, w, h: hgt },
  );
}

/** Where the picture point `p` (pixels, y up) is on screen in the mask tool (the picture at rest). */
function pictureToScreen(s, p) {
  const [l, t, r, b] = s.picture.screen_frame;
  return [l + (p[0] / s.picture.width) * (r - l), t + ((s.picture.height - p[1]) / s.picture.height) * (b - t)];
}

async function layout() {
  return JSON.parse(await h.page.evaluate(() => globalThis.arapLayout()));
}

async function clickOverlay(name) {
  const r = (await layout()).overlays[name];
  assert.ok(r, `${name} is on screen`);
  await h.page.mouse.click(r[0] + r[2] / 2, r[1] + r[3] / 2, { delay: 60 });
}

/** Which of the two parts (left or right of x = 0.5 w) each rest vertex is in. */
function leftOf(s) {
  return s.rest.map((p) => p[0] < 0.5 * s.picture.width);
}

test('"Try a drawing" opens the bundled drawing, background removed and pinned', async () => {
  // (`?test-panic`: the restart test below makes the app panic.)
  await h.page.goto(h.baseUrl + '?test-panic');
  await h.page.waitForFunction(() => typeof globalThis.arapLayout === 'function', null, { timeout: 60_000 });
  await h.waitState((s) => s.frames > 2 && s.welcome && !s.busy, 'the first-visit card');
  await h.waitState(() => true, 'a frame');
  await clickOverlay('try-drawing');
  const s = await h.waitState(
    (s) => s.picture?.mask && s.picture.width !== 512 && !s.busy && s.progress === null,
    'the bundled drawing',
  );
  assert.equal(s.error, null);
  assert.equal(s.welcome, false);
  assert.equal(s.picture.mask.source, 'removed-background', 'the paper is removed');
  assert.ok(s.picture.mask.inside > 0.05 && s.picture.mask.inside < 0.7, `inside ${s.picture.mask.inside}`);
  assert.equal(s.handles.length, 3, 'pinned ready to drag (feet and a hand)');
  console.log(
    `# drawing.jpg ${s.picture.width} x ${s.picture.height}: ${s.picture.mask.parts} part(s), ` +
      `${(100 * s.picture.mask.inside).toFixed(1)} % inside, ${s.vertices.length} vertices, ${s.picture.mesh_ms.toFixed(0)} ms`,
  );
});

/**
 * The mean luminance of the canvas pixels at the midpoints of the mesh's
 * boundary edges (the mesh reaches about a pixel past the silhouette: a
 * picture textured with its paper shows a light fringe there), and at the
 * mean of the vertices (inside the figure).
 */
function edgeAndMiddle(s, image, offset) {
  const count = new Map();
  for (const t of s.triangles) {
    for (const [a, b] of [[t[0], t[1]], [t[1], t[2]], [t[2], t[0]]]) {
      const key = a < b ? `${a},${b}` : `${b},${a}`;
      count.set(key, (count.get(key) ?? 0) + 1);
    }
  }
  const luminance = ([x, y]) => {
    const i = (Math.round(y) * image.width + Math.round(x)) * image.channels;
    return 0.299 * image.pixels[i] + 0.587 * image.pixels[i + 1] + 0.114 * image.pixels[i + 2];
  };
  let [sum, n] = [0, 0];
  for (const [key, c] of count) {
    if (c !== 1) continue;
    const [a, b] = key.split(',').map(Number);
    const [p, q] = [s.screen_vertices[a], s.screen_vertices[b]];
    sum += luminance([(p[0] + q[0]) / 2 - offset[0], (p[1] + q[1]) / 2 - offset[1]]);
    n += 1;
  }
  const v = s.screen_vertices;
  const middle = [0, 1].map((k) => v.reduce((t, p) => t + p[k], 0) / v.length - offset[k]);
  return { edge: sum / n, middle: luminance(middle) };
}

test('the drawing is drawn cut out of its paper, and so again when its autosave comes back', async () => {
  const offset = await h.page.evaluate(() => {
    const r = document.getElementById('arap-canvas').getBoundingClientRect();
    return [r.left, r.top];
  });
  let s = await h.state();
  await h.frames(3);
  const opened = edgeAndMiddle(s, await h.screenshot('drawing-cut-out.png'), offset);
  // Save (a view change and back), reload: the scene's texture is made anew.
  for (let k = 0; k < 2; k++) {
    // Each toggle saved before the next (the last save has the wireframe off).
    const saves = (await h.state()).autosaves;
    await h.page.keyboard.press('w');
    await h.waitState((t) => t.autosaves > saves && !t.busy, 'an autosave', 20_000);
  }
  await h.page.reload();
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  s = await h.waitState(
    (t) => !t.busy && t.frames > 2 && t.picture?.width === s.picture.width && t.handles.length === 3,
    'the restored drawing',
    60_000,
  );
  await h.frames(3);
  const restored = edgeAndMiddle(s, await h.screenshot('drawing-restored.png'), offset);
  console.log(`# mesh edge luminance ${opened.edge.toFixed(0)} opened, ${restored.edge.toFixed(0)} restored; middle ${opened.middle.toFixed(0)}, ${restored.middle.toFixed(0)}`);
  for (const [when, l] of [['opened', opened], ['restored', restored]]) {
    assert.ok(l.middle > 150, `${when}: textured (the paper inside the figure shows), ${l.middle}`);
    assert.ok(l.edge < 80, `${when}: no paper fringe along the mesh's edge, ${l.edge}`);
  }
  assert.equal(s.error, null);
});

test('a photo of a drawing: silhouette found, a cut separates the legs, pin and drag', { timeout: 300_000 }, async () => {
  const [W, H] = [900, 600];
  const bytes = await dropDrawingPhoto('legs.jpg', W, H);
  // (Making the JPEG blocks the page itself: watch from the drop on.)
  await watchFrames();
  let s = await h.waitState(
    (s) => s.picture?.width === W && s.picture.mask && !s.busy && s.progress === null,
    'the dropped photo',
  );
  let gaps = await frameGaps();
  console.log(`# legs.jpg (${bytes} bytes): ${s.vertices.length} vertices in ${s.picture.mesh_ms.toFixed(0)} ms, largest frame gap ${gaps.max.toFixed(0)} ms`);
  assert.equal(s.error, null);
  assert.equal(s.picture.mask.source, 'removed-background');
  assert.equal(s.picture.mask.parts, 1, 'the legs touch');
  // Two ellipses of 0.15 x 0.3 of the picture: about 2 * pi * 0.045 = 28 %.
  assert.ok(Math.abs(s.picture.mask.inside - 0.283) < 0.03, `inside ${s.picture.mask.inside}`);
  assert.ok(s.picture.mask.automatic_threshold > 0, 'the automatic threshold is shown');
  assert.ok(gaps.max < MAX_GAP_MS, `frames kept coming (largest gap ${gaps.max} ms)`);

  // The mask tool: the picture at rest, the cut tool, a line down the middle.
  await h.page.keyboard.press('c');
  s = await h.waitState((s) => s.tool === 'mask', 'the mask tool');
  await h.frames(3);
  s = await h.state();
  // Opening it changes no setting (its threshold slider once took its own
  // rounding of the automatic threshold for a change: an undo step and a
  // remesh on every opening).
  assert.equal(s.picture.mask_settings.threshold, null, 'the threshold stays automatic');
  await clickOverlay('mask-cut');
  s = await h.state();
  const top = pictureToScreen(s, [0.5 * W, 0.9 * H]);
  const bottom = pictureToScreen(s, [0.5 * W, 0.1 * H]);
  await watchFrames();
  await h.page.mouse.move(top[0], top[1]);
  await h.page.mouse.down();
  for (let i = 1; i <= 12; i++) {
    await h.page.mouse.move(top[0], top[1] + ((bottom[1] - top[1]) * i) / 12);
    await h.frames(1);
  }
  await h.page.mouse.up();
  s = await h.waitState((s) => s.picture.mask.parts === 2 && s.picture.mask.edits === 1 && !s.busy && s.progress === null, 'the cut');
  gaps = await frameGaps();
  console.log(`# cut: 2 parts, ${s.vertices.length} vertices, remeshed in ${s.picture.mesh_ms.toFixed(0)} ms, largest frame gap ${gaps.max.toFixed(0)} ms`);
  assert.ok(gaps.max < MAX_GAP_MS, `frames kept coming (largest gap ${gaps.max} ms)`);
  // No triangle crosses the cut: every triangle is on one side.
  const left = leftOf(s);
  assert.ok(s.triangles.every((t) => t.every((v) => left[v] === left[t[0]])), 'the mesh is cut in two');

  // Undo and redo the cut (each a remesh).
  await h.page.keyboard.press('Control+z');
  s = await h.waitState((s) => s.picture.mask.parts === 1 && s.picture.mask.edits === 0 && !s.busy && s.progress === null, 'the undo');
  await h.page.keyboard.press('Control+Shift+z');
  s = await h.waitState((s) => s.picture.mask.parts === 2 && s.picture.mask.edits === 1 && !s.busy && s.progress === null, 'the redo');

  // Back to pins: pin each leg, drag the right one; the left one stays.
  await h.page.keyboard.press('c');
  s = await h.waitState((s) => s.tool === 'pins', 'the pins tool');
  await h.frames(4);
  s = await h.state();
  const side = leftOf(s);
  const nearest = (want, isLeft) => {
    let best = -1;
    for (let v = 0; v < s.rest.length; v++) {
      if (side[v] !== isLeft) continue;
      if (best < 0 || dist2(s.rest[v], want) < dist2(s.rest[best], want)) best = v;
    }
    return best;
  };
  const a = nearest([0.36 * W, 0.5 * H], true);
  const b = nearest([0.64 * W, 0.5 * H], false);
  await h.page.mouse.click(...s.screen_vertices[a]);
  s = await h.waitState((s) => s.handles.length === 1 && !s.busy, 'the first pin');
  const [x0, y0] = s.screen_vertices[b];
  const leftBefore = s.vertices.filter((_, v) => side[v]);
  await h.page.mouse.move(x0, y0);
  await h.page.mouse.down();
  for (let i = 1; i <= 8; i++) {
    await h.page.mouse.move(x0 + 10 * i, y0 - 5 * i);
    await h.frames(1);
  }
  await h.page.mouse.up();
  s = await h.waitState((s) => s.handles.length === 2 && !s.busy && dist2(s.screen_vertices[b], [x0 + 80, y0 - 40]) < 2, 'the drag');
  const leftAfter = s.vertices.filter((_, v) => side[v]);
  const moved = Math.max(...leftAfter.map((p, k) => dist2(p, leftBefore[k])));
  assert.ok(moved < 1e-6, `the left leg stayed (moved ${moved} px)`);
  const pin = s.handles[1];
  assert.ok(dist2(handlePoint(s.vertices, s.triangles, pin), pin.position) < 0.5, 'the dragged pin is on its target');
});

test('a restart after a panic brings the photo back with its cut, its pins and its pose', { timeout: 300_000 }, async () => {
  const before = await h.state();
  assert.equal(before.picture.mask.edits, 1, 'the legs test left a cut');
  assert.equal(before.handles.length, 2);
  await h.page.evaluate(() => globalThis.arapDebugPanic());
  await h.page.locator('#crash').waitFor({ state: 'visible', timeout: 10_000 });
  // The dead instance's hook goes; the restarted editor defines its own.
  await h.page.evaluate(() => delete globalThis.arapState);
  await h.page.locator('#crash-reload').click();
  await h.page.locator('#crash').waitFor({ state: 'hidden', timeout: 10_000 });
  await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
  const s = await h.waitState(
    (s) => s.picture?.mask && !s.busy && s.progress === null && s.handles.length === 2,
    'the re-opened photo with its pins',
    120_000,
  );
  assert.equal(s.error, null);
  assert.deepEqual(s.picture.mask_settings, before.picture.mask_settings, 'the mask settings are back');
  assert.equal(s.picture.mask.parts, 2, 'still cut in two');
  assert.equal(s.rest.length, before.rest.length, 'the same mesh');
  assert.deepEqual(s.handles, before.handles, 'the pins are back');
  const worst = Math.max(...s.vertices.map((v, i) => dist2(v, before.vertices[i])));
  assert.ok(worst < 1e-6, `the pose is back (${worst})`);
});

test('worker times for 1000 x 1000 and 4000 x 3000 drawing photos', { timeout: 600_000 }, async () => {
  if (!h.page.url().startsWith(h.baseUrl)) {
    // Run alone (--test-name-pattern): open the editor first.
    await h.page.goto(h.baseUrl);
    await h.page.waitForFunction(() => typeof globalThis.arapState === 'function', null, { timeout: 60_000 });
    await h.waitState((s) => s.frames > 2 && !s.busy, 'the first frames');
  }
  // The page's own frame gaps when idle, for comparison.
  await watchFrames();
  await h.page.waitForTimeout(1500);
  const idle = await frameGaps();
  console.log(`# idle: ${idle.frames} frames in 1.5 s, largest frame gap ${idle.max.toFixed(0)} ms`);
  for (const [W, H] of [
    [1000, 1000],
    [4000, 3000],
  ]) {
    const t0 = Date.now();
    const bytes = await dropDrawingPhoto(`photo${W}.jpg`, W, H);
    await watchFrames();
    const s = await h.waitState((s) => s.picture?.width === W && s.picture.mask && !s.busy && s.progress === null, `the ${W} x ${H} photo`, 300_000);
    const wall = Date.now() - t0;
    const gaps = await frameGaps();
    assert.equal(s.error, null);
    assert.equal(s.picture.mask.source, 'removed-background');
    assert.equal(s.picture.mask.parts, 1);
    console.log(
      `# ${W} x ${H} drawing photo (${(bytes / 1e6).toFixed(2)} MB JPEG): background removal + meshing in the worker ` +
        `${s.picture.mesh_ms.toFixed(0)} ms (request to result; ${wall} ms from making the JPEG to the document), ` +
        `${s.vertices.length} vertices, ${gaps.frames} frames, largest frame gap ${gaps.max.toFixed(0)} ms`,
    );
    // Reported, not held to MAX_GAP_MS: opening the result (the texture's
    // upload, the solver's set-up) takes a frame or two of the page's own.
    assert.ok(gaps.max < 1000, `the page never froze (largest gap ${gaps.max} ms)`);
  }
});
