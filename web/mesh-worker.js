// The editor's mesh worker: reads a big OBJ and builds its solver off the
// page's thread, with the same wasm bundle as the page (see
// crates/arap-wasm/src/editor/mesh_worker.rs for the messages).
import init, { prepareMeshJob } from './arap_wasm.js';

const ready = init();

self.onmessage = async (event) => {
  const { id, name, bytes } = event.data;
  try {
    await ready;
    const start = performance.now();
    const snapshot = prepareMeshJob(bytes, name, (fraction) => self.postMessage({ type: 'progress', id, fraction }));
    const ms = performance.now() - start;
    console.log(`arap mesh worker: ${name} prepared in ${ms.toFixed(0)} ms (snapshot ${(snapshot.length / 1e6).toFixed(1)} MB)`);
    self.postMessage({ type: 'done', id, ms, snapshot }, [snapshot.buffer]);
  } catch (e) {
    self.postMessage({ type: 'error', id, message: e && e.message ? e.message : String(e) });
  }
};
