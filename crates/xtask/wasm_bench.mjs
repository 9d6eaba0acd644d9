// The drag frame of the solver benchmark's 100k disk in Node's wasm, for
// `cargo xtask bench` (see crates/xtask/src/bench.rs): the same mesh and
// handles (ARAP_WASM_CASE, written by the benchmark) through the JavaScript
// package (ARAP_PKG), the same moves of the first handle. Prints a
// `summary:` line with `wasm_new_ms_100k` and `wasm_frame_ms_100k` (median).
import { readFileSync } from 'node:fs';
import { join } from 'node:path';

const { Deformer } = await import(join(process.env.ARAP_PKG, 'node.js'));
const c = JSON.parse(readFileSync(process.env.ARAP_WASM_CASE, 'utf8'));
const positions = Float64Array.from(c.positions);
const triangles = Uint32Array.from(c.triangles);

const t0 = performance.now();
const d = new Deformer(positions, triangles);
const newMs = performance.now() - t0;
d.setHandles(Uint32Array.from(c.handles));
const rest = d.currentTargets();
const targets = Float64Array.from(rest);
const out = new Float64Array(positions.length);
let frame = 0;
const step = () => {
  frame += 1;
  targets[0] = rest[0] + 0.002 * frame;
  targets[1] = rest[1] + 0.001 * frame;
  d.solveInto(targets, out);
};
for (let i = 0; i < 3; i++) step();
const times = [];
for (let i = 0; i < 31; i++) {
  const t = performance.now();
  step();
  times.push(performance.now() - t);
}
times.sort((a, b) => a - b);
console.log(
  `wasm: ${d.vertexCount} vertices, new Deformer ${newMs.toFixed(1)} ms, drag frame ${times[15].toFixed(2)} ms (median of 31)`,
);
console.log(`summary: wasm_new_ms_100k=${newMs.toFixed(3)} wasm_frame_ms_100k=${times[15].toFixed(3)}`);
