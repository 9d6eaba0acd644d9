// The editor's mesh worker, with the same wasm bundle as the page: reads a
// big OBJ and builds its solver off the page's thread (messages in
// crates/arap-wasm/src/editor/mesh_worker.rs), or, as the refactor worker,
// builds the solver of a mesh for a new starch field (refactor_worker.rs).
import init, { prepareMeshJob, refactorJob } from './arap_wasm.js';

const ready = init();

function answer(id, what, run) {
  const start = performance.now();
  const snapshot = run();
  const ms = performance.now() - start;
  console.log(`arap mesh worker: ${what} in ${ms.toFixed(0)} ms (snapshot ${(snapshot.length / 1e6).toFixed(1)} MB)`);
  self.postMessage({ type: 'done', id, ms, snapshot }, [snapshot.buffer]);
}

self.onmessage = async (event) => {
  const { id, kind } = event.data;
  try {
    await ready;
    if (kind === 'refactor') {
      const { positions, triangles, stiffness } = event.data;
      answer(id, 'starch refactored', () => refactorJob(positions, triangles, stiffness));
    } else {
      const { name, bytes, stiffness } = event.data;
      const progress = (fraction) => self.postMessage({ type: 'progress', id, fraction });
      answer(id, `${name} prepared`, () => prepareMeshJob(bytes, name, stiffness ?? new Float64Array(0), progress));
    }
  } catch (e) {
    self.postMessage({ type: 'error', id, message: e && e.message ? e.message : String(e) });
  }
};
