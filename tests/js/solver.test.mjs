// Node tests of the JavaScript package written by `cargo xtask pkg`:
// results equal the Rust CLI's, every error path throws a readable Error,
// and a long solve loop does not grow memory. Run by `cargo xtask test`
// (ARAP_PKG = the package folder, ARAP_BIN = the `arap` binary).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, mkdtempSync, writeFileSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, '..', '..');
const pkg = process.env.ARAP_PKG ?? join(root, 'pkg');
const arapBin = process.env.ARAP_BIN;
const arap = await import(join(pkg, 'node.js'));
const { Deformer, meshPicture } = arap;

function readObjVertices(text) {
  return text.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(/\s+/).slice(1, 3).map(Number));
}

test('deforms the bundled meshes exactly like the CLI', { skip: !arapBin && 'ARAP_BIN not set' }, () => {
  const dir = mkdtempSync(join(tmpdir(), 'arap-js-'));
  for (const name of ['figure', 'annulus', 'bar']) {
    const objPath = join(root, 'assets', `${name}.obj`);
    const handlesPath = join(root, 'assets', `${name}.handles.json`);
    const out = join(dir, `${name}.obj`);
    execFileSync(arapBin, ['deform', objPath, '--handles', handlesPath, '-o', out]);
    const expected = readObjVertices(readFileSync(out, 'utf8'));

    const d = Deformer.fromObj(readFileSync(objPath, 'utf8'));
    d.setHandlesJson(readFileSync(handlesPath, 'utf8'));
    const got = d.solve(d.currentTargets());
    assert.equal(got.length, 2 * expected.length);
    let diagonal = 0;
    const rest = d.restPositions();
    let [minX, minY, maxX, maxY] = [Infinity, Infinity, -Infinity, -Infinity];
    for (let i = 0; i < rest.length; i += 2) {
      minX = Math.min(minX, rest[i]); maxX = Math.max(maxX, rest[i]);
      minY = Math.min(minY, rest[i + 1]); maxY = Math.max(maxY, rest[i + 1]);
    }
    diagonal = Math.hypot(maxX - minX, maxY - minY);
    let worst = 0;
    expected.forEach(([x, y], v) => { worst = Math.max(worst, Math.hypot(got[2 * v] - x, got[2 * v + 1] - y)); });
    assert.ok(worst <= 1e-9 * diagonal, `${name}: differs from the CLI by ${worst}`);
    d.free();
  }
});

test('typed arrays in, typed arrays out, with solveInto reusing the output', () => {
  // A 3 x 2 grid of squares.
  const positions = new Float64Array([0, 0, 1, 0, 2, 0, 3, 0, 0, 1, 1, 1, 2, 1, 3, 1]);
  const triangles = new Uint32Array([0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6]);
  const d = new Deformer(positions, triangles);
  assert.equal(d.vertexCount, 8);
  assert.equal(d.triangleCount, 6);
  d.setHandles(new Uint32Array([0, 4, 3, 7]));
  assert.equal(d.handleCount, 4);
  const out = new Float64Array(16);
  d.solveInto(new Float64Array([0, 0, 0, 1, 3, 1, 3, 2]), out);
  assert.ok(Math.abs(out[6] - 3) < 1e-4 && Math.abs(out[7] - 1) < 1e-4, `vertex 3 at ${out[6]}, ${out[7]}`);
  const located = d.locate(0.5, 0.25);
  assert.equal(located.length, 4);
  d.setPointHandles(new Uint32Array([0, 5]), new Float64Array([1, 0, 0, 0.2, 0.3, 0.5]));
  assert.equal(d.solve(new Float64Array([0, 0, 2.5, 0.5])).length, 16);
  d.free();
});

test('every bad input throws an Error with a readable message', () => {
  const positions = new Float64Array([0, 0, 1, 0, 0, 1]);
  const triangles = new Uint32Array([0, 1, 2]);
  const throwsWith = (f, pattern) => assert.throws(f, (e) => e instanceof Error && pattern.test(e.message),
    `expected an Error matching ${pattern}`);
  throwsWith(() => new Deformer(new Float64Array([0, 0, 1]), triangles), /odd length/);
  throwsWith(() => new Deformer(positions, new Uint32Array([0, 1])), /multiple of 3/);
  throwsWith(() => new Deformer(positions, new Uint32Array([0, 1, 7])), /refers to vertex 7/);
  throwsWith(() => new Deformer(new Float64Array([0, 0, NaN, 0, 0, 1]), triangles), /NaN/);
  throwsWith(() => new Deformer(new Float64Array([0, 0, 1, 0, 2, 0]), triangles), /zero area/);
  throwsWith(() => new Deformer(new Float64Array(0), new Uint32Array(0)), /no triangles/);
  throwsWith(() => Deformer.fromObj('v 0 0\nv 1 0\nf 1 2 3\n'), /only 2/);
  const d = new Deformer(positions, triangles);
  // Solving before any handle is set: targets must be empty.
  throwsWith(() => d.solve(new Float64Array([1, 2])), /0 handles are set/);
  assert.deepEqual(Array.from(d.solve(new Float64Array(0))), [0, 0, 1, 0, 0, 1]);
  throwsWith(() => d.setHandles(new Uint32Array([5])), /vertex 5/);
  throwsWith(() => d.setPointHandles(new Uint32Array([0]), new Float64Array([0.5, 0.6, 0.2])), /barycentric/);
  throwsWith(() => d.setPointHandles(new Uint32Array([0]), new Float64Array([1])), /3 weights/);
  throwsWith(() => d.setHandlesJson('{"handles": [{"vertex": 9, "position": [0, 0]}]}'), /vertex 9/);
  throwsWith(() => d.setHandlesJson('not json'), /handles JSON/);
  d.setHandles(new Uint32Array([0, 1]));
  throwsWith(() => d.solve(new Float64Array([0, 0, 1])), /odd length/);
  throwsWith(() => d.solve(new Float64Array([0, 0])), /1 handle targets, but 2/);
  throwsWith(() => d.solve(new Float64Array([0, 0, Infinity, 0])), /NaN or infinite/);
  throwsWith(() => d.solveInto(new Float64Array([0, 0, 1, 0]), new Float64Array(4)), /length/);
  throwsWith(() => meshPicture(new Uint8Array([1, 2, 3])), /.+/);
  d.free();
  throwsWith(() => d.solve(new Float64Array([0, 0, 1, 0])), /null pointer|freed|moved/);
});

test('a 1000-frame solve loop does not grow memory', () => {
  const d = Deformer.fromObj(readFileSync(join(root, 'assets', 'figure.obj'), 'utf8'));
  d.setHandlesJson(readFileSync(join(root, 'assets', 'figure.handles.json'), 'utf8'));
  const targets = d.currentTargets();
  const out = new Float64Array(2 * d.vertexCount);
  for (let i = 0; i < 20; i++) d.solveInto(targets, out);
  const before = arap.memoryBytes();
  for (let frame = 0; frame < 1000; frame++) {
    targets[targets.length - 1] += 0.0005;
    d.solveInto(targets, out);
  }
  assert.equal(arap.memoryBytes(), before, 'wasm memory grew during the loop');
  d.free();
});

test('frame time in Node at 10k and 100k vertices (printed)', () => {
  for (const side of [100, 316]) {
    const positions = new Float64Array(2 * side * side);
    for (let r = 0; r < side; r++) for (let c = 0; c < side; c++) {
      positions[2 * (r * side + c)] = c / (side - 1);
      positions[2 * (r * side + c) + 1] = r / (side - 1);
    }
    const tris = [];
    for (let r = 0; r < side - 1; r++) for (let c = 0; c < side - 1; c++) {
      const v = r * side + c;
      tris.push(v, v + 1, v + side + 1, v, v + side + 1, v + side);
    }
    let t = performance.now();
    const d = new Deformer(positions, new Uint32Array(tris));
    const precompute = performance.now() - t;
    const corners = new Uint32Array([0, side - 1, side * side - 1, side * (side - 1)]);
    t = performance.now();
    d.setHandles(corners);
    const pins = performance.now() - t;
    const targets = new Float64Array([0, 0, 1, 0, 1.3, 1.2, 0, 1]);
    const out = new Float64Array(2 * side * side);
    d.solveInto(targets, out);
    const frames = side > 200 ? 20 : 100;
    t = performance.now();
    for (let k = 0; k < frames; k++) { targets[4] += 0.001; d.solveInto(targets, out); }
    const frame = (performance.now() - t) / frames;
    console.log(`node: ${side * side} vertices: precompute ${precompute.toFixed(0)} ms, set 4 pins ${pins.toFixed(1)} ms, frame ${frame.toFixed(2)} ms`);
    d.free();
  }
});
