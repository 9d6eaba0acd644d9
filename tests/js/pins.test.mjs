// Node tests of the pin kinds, modes, starch and overlap in the JavaScript
// package: the same properties the Rust tests hold the library to, reached
// through the module's own API.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const pkg = process.env.ARAP_PKG ?? join(here, '..', '..', 'pkg');
const { Deformer } = await import(join(pkg, 'node.js'));

// A bar of `cols` x `rows` squares, each split into two triangles
// (counter-clockwise); vertex (i, j) is `j * (cols + 1) + i`.
function bar(cols, rows) {
  const positions = [];
  for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) positions.push(i, j);
  const triangles = [];
  const v = (i, j) => j * (cols + 1) + i;
  for (let j = 0; j < rows; j++) {
    for (let i = 0; i < cols; i++) {
      triangles.push(v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j), v(i + 1, j + 1), v(i, j + 1));
    }
  }
  return { positions: new Float64Array(positions), triangles: new Uint32Array(triangles), v };
}

const maxDiff = (a, b) => a.reduce((m, x, i) => Math.max(m, Math.abs(x - b[i])), 0);

test('advanced pins turned with the whole target turn the result rigidly', () => {
  const { positions, triangles, v } = bar(10, 2);
  const d = new Deformer(positions, triangles);
  const pins = new Uint32Array([v(0, 1), v(10, 1)]);
  d.setPins(pins, ['advanced', 'advanced']);
  const angle = 0.7;
  const [c, s] = [Math.cos(angle), Math.sin(angle)];
  const turn = (x, y) => [c * x - s * y + 3, s * x + c * y - 1];
  const targets = new Float64Array([...turn(0, 1), angle, 1, ...turn(10, 1), angle, 1]);
  const out = new Float64Array(positions.length);
  d.solvePinsInto(targets, out);
  const expected = [];
  for (let k = 0; k < positions.length; k += 2) expected.push(...turn(positions[k], positions[k + 1]));
  assert.ok(maxDiff(out, expected) < 1e-6, `off a rigid motion by ${maxDiff(out, expected)}`);
  assert.deepEqual(Array.from(d.currentPinTargets()), Array.from(targets));

  // Turning one end's pin on the spot (a right-hand side only) bends the bar.
  const still = new Float64Array([0, 1, 0.6, 1, 10, 1, 0, 1]);
  d.solvePinsInto(still, out);
  const restDiff = maxDiff(out, positions);
  assert.ok(restDiff > 0.05, `a turned pin moved the bar by only ${restDiff}`);
  assert.ok(Math.hypot(out[2 * v(0, 1)] - 0, out[2 * v(0, 1) + 1] - 1) < 1e-6, 'the advanced pin left its position');
  // The edge leaving the turned pin along the bar turns with it.
  const [a, b] = [v(0, 1), v(1, 1)];
  const edgeAngle = Math.atan2(out[2 * b + 1] - out[2 * a + 1], out[2 * b] - out[2 * a]);
  assert.ok(Math.abs(edgeAngle - 0.6) < 0.15, `edge turned by ${edgeAngle} for a pin turned by 0.6`);

  assert.throws(() => d.setPins(pins, ['position', 'twist']), /pin 1: unknown kind "twist"/);
  assert.throws(() => d.solvePinsInto(new Float64Array([0, 1, 0, 0, 10, 1, 0, 1]), out), /scale/);
  d.free();
});

test('modes: distort, normal and rigid are selectable and give different bends', () => {
  const { positions, triangles, v } = bar(10, 2);
  const d = new Deformer(positions, triangles);
  d.setHandles(new Uint32Array([v(0, 0), v(0, 2), v(10, 0), v(10, 2)]));
  // Both ends pushed together: the bar must bend, and the modes differ.
  const targets = new Float64Array([0, 0, 0, 2, 6, 3, 6, 5]);
  assert.equal(d.mode, 'normal');
  const results = {};
  for (const mode of ['distort', 'normal', 'rigid']) {
    d.setMode(mode);
    assert.equal(d.mode, mode);
    results[mode] = d.solve(targets);
    assert.ok(results[mode].every(Number.isFinite));
  }
  assert.ok(maxDiff(results.distort, results.normal) > 1e-3, 'distort equals normal');
  assert.ok(maxDiff(results.rigid, results.normal) > 1e-6, 'rigid equals normal');
  assert.throws(() => d.setMode('stiff'), /unknown mode "stiff"/);
  assert.equal(d.mode, 'rigid', 'a refused mode changed the mode');
  d.free();
});

test('starch paints a smooth field that changes the bend, and bad starch is refused', () => {
  const { positions, triangles, v } = bar(10, 2);
  const d = new Deformer(positions, triangles);
  d.setHandles(new Uint32Array([v(0, 1), v(10, 1)]));
  const targets = new Float64Array([0, 1, 8, 4]);
  const plain = d.solve(targets);
  d.setStarch(new Uint32Array([v(5, 1)]), new Float64Array([1]), new Float64Array([3]));
  const field = d.stiffness();
  assert.equal(field.length, d.vertexCount);
  assert.equal(field[v(5, 1)], 1);
  assert.ok(field[v(7, 1)] > 0 && field[v(7, 1)] < 1, `no falloff: ${field[v(7, 1)]}`);
  assert.equal(field[v(0, 1)], 0);
  const starched = d.solve(targets);
  assert.ok(maxDiff(plain, starched) > 1e-3, 'starch did not change the result');
  assert.throws(() => d.setStarch(new Uint32Array([0]), new Float64Array([1.5]), new Float64Array([1])), /amount 1.5/);
  assert.deepEqual(Array.from(d.stiffness()), Array.from(field), 'a refused starch changed the field');
  d.free();
});

test('overlap pins reorder the triangles, from the handles file too', () => {
  const { positions, triangles, v } = bar(10, 2);
  const d = new Deformer(positions, triangles);
  const count = d.triangleCount;
  const identity = Array.from({ length: count }, (_, i) => i);
  assert.deepEqual(Array.from(d.drawOrder()), identity);
  // Vertex (0, 0) is in the first triangles; brought forward, they are drawn last.
  d.setOverlap(new Uint32Array([v(0, 0)]), new Float64Array([1]), new Float64Array([1.5]));
  const order = Array.from(d.drawOrder());
  assert.deepEqual([...order].sort((a, b) => a - b), identity, 'not a permutation');
  const last = order[count - 1];
  assert.ok([0, 1, 2].some((k) => triangles[3 * last + k] === v(0, 0)), `triangle ${last} drawn last`);
  d.setOverlap(new Uint32Array([]), new Float64Array([]), new Float64Array([]));
  assert.deepEqual(Array.from(d.drawOrder()), identity);
  assert.throws(
    () => d.setOverlap(new Uint32Array([999]), new Float64Array([1]), new Float64Array([1])),
    /overlap entry 0: vertex 999 does not exist/,
  );
  d.setHandlesJson(JSON.stringify({
    handles: [{ vertex: 0, position: [0, 0] }, { vertex: v(10, 2), position: [10, 2] }],
    overlap: [{ vertex: v(10, 2), depth: -1, extent: 1.5 }],
  }));
  const back = Array.from(d.drawOrder());
  assert.ok([0, 1, 2].some((k) => triangles[3 * back[0] + k] === v(10, 2)), 'the far end was not sent back');
  d.free();
});

test('a rigid frame in pieces ends where the whole frame does', () => {
  const { positions, triangles, v } = bar(16, 3);
  const targets = new Float64Array([0, 1, 0, 1, 9, 7, 0, 1]);
  const pins = new Uint32Array([v(0, 1), v(16, 1)]);
  const whole = new Deformer(positions, triangles);
  whole.setMode('rigid');
  whole.setPins(pins, ['position', 'position']);
  const want = new Float64Array(positions.length);
  whole.solvePinsInto(targets, want);

  const d = new Deformer(positions, triangles);
  d.setMode('rigid');
  d.setPins(pins, ['position', 'position']);
  const out = new Float64Array(positions.length);
  assert.equal(d.solvePinsPartlyInto(targets, 1, out), false, 'one iteration is not all of them');
  const first = Float64Array.from(out);
  assert.ok(maxDiff(first, want) > 1e-6);
  let pieces = 1;
  while (!d.refineInto(1, out)) pieces++;
  assert.ok(pieces >= 3, `${pieces} pieces`);
  assert.deepEqual(Array.from(out), Array.from(want));
  // Nothing left to do: out is left alone, and the answer is true.
  const untouched = new Float64Array(positions.length);
  assert.equal(d.refineInto(4, untouched), true);
  assert.ok(untouched.every((x) => x === 0));
  assert.throws(() => d.refineInto(1, new Float64Array(3)), /out must have length/);
  // Outside rigid mode a partial solve is the whole one.
  d.setMode('normal');
  assert.equal(d.solvePinsPartlyInto(targets, 0, out), true);
});
