// The editor's picture worker: meshes a picture off the page's thread, with
// the same wasm bundle as the page (see crates/arap-wasm/src/picture_worker.rs
// for the messages).
import init, { meshPictureJob } from './arap_wasm.js';

const ready = init();

self.onmessage = async (event) => {
  const { id, name, density, mask, texture, bytes } = event.data;
  try {
    await ready;
    const start = performance.now();
    const out = meshPictureJob(bytes, name, density, mask, texture, (fraction) =>
      self.postMessage({ type: 'progress', id, fraction }),
    );
    const ms = performance.now() - start;
    console.log(`arap picture worker: ${name} (${out.width} x ${out.height}) meshed at density ${density} in ${ms.toFixed(0)} ms`);
    const transfer = [out.positions.buffer, out.triangles.buffer, out.texcoords.buffer, out.maskCells.buffer];
    if (out.texture) transfer.push(out.texture.buffer);
    self.postMessage({ type: 'done', id, ms, ...out }, transfer);
  } catch (e) {
    self.postMessage({ type: 'error', id, message: e && e.message ? e.message : String(e) });
  }
};
