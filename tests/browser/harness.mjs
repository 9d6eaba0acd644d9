// Shared set-up of the browser tests (editor, picture and animation): serves
// dist/ on 127.0.0.1 (a free port), launches Debian's Chromium through
// playwright-core, and offers the page helpers (arapState, frames, file drops,
// PNG decoding). Not a test file itself.

import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import zlib from 'node:zlib';
import { chromium } from 'playwright-core';

const here = path.dirname(fileURLToPath(import.meta.url));
export const root = path.resolve(here, '..', '..');
export const dist = path.resolve(process.env.ARAP_DIST ?? path.join(root, 'dist'));
export const outDir = path.join(here, 'out');
const chromiumPath = process.env.CHROMIUM ?? '/usr/bin/chromium';

const MIME = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.wasm': 'application/wasm',
  '.css': 'text/css; charset=utf-8',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
};

function serveDist() {
  return new Promise((resolve, reject) => {
    const s = http.createServer((req, res) => {
      const url = new URL(req.url, 'http://localhost');
      let rel = decodeURIComponent(url.pathname);
      if (rel.endsWith('/')) rel += 'index.html';
      const file = path.join(dist, path.normalize(rel));
      if (!file.startsWith(dist) || !fs.existsSync(file) || !fs.statSync(file).isFile()) {
        res.writeHead(404).end('not found');
        return;
      }
      res.writeHead(200, {
        'Content-Type': MIME[path.extname(file)] ?? 'application/octet-stream',
        'Cache-Control': 'no-cache',
      });
      fs.createReadStream(file).pipe(res);
    });
    s.on('error', reject);
    s.listen(0, '127.0.0.1', () => resolve(s));
  });
}

/**
 * Starts the server and the browser; returns the harness (call `close()` at
 * the end). `hasTouch` gives the page touch events (for the touch gestures).
 */
export async function launch({ hasTouch = false } = {}) {
  assert.ok(fs.existsSync(path.join(dist, 'index.html')), `no ${dist}/index.html: run \`cargo xtask dist\``);
  assert.ok(fs.existsSync(chromiumPath), `no Chromium at ${chromiumPath} (apt-get install chromium)`);
  fs.mkdirSync(outDir, { recursive: true });
  const profileDir = fs.mkdtempSync(path.join(os.tmpdir(), 'arap-chromium-'));
  const server = await serveDist();
  const context = await chromium.launchPersistentContext(profileDir, {
    executablePath: chromiumPath,
    headless: true,
    viewport: { width: 1280, height: 800 },
    hasTouch,
    acceptDownloads: true,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
  });
  const page = context.pages()[0] ?? (await context.newPage());
  const consoleLines = [];
  page.on('console', (m) => consoleLines.push(`[${m.type()}] ${m.text()}`));
  page.on('pageerror', (e) => consoleLines.push(`[pageerror] ${e.message}`));
  const h = {
    page,
    context,
    consoleLines,
    baseUrl: `http://127.0.0.1:${server.address().port}/`,
    async close() {
      await context.close();
      server.close();
      fs.rmSync(profileDir, { recursive: true, force: true });
    },
    async state() {
      return JSON.parse(await page.evaluate(() => globalThis.arapState()));
    },
    /** Waits until `pred(state)` holds, polling once per animation frame. */
    async waitState(pred, what, timeout = 60_000) {
      const start = Date.now();
      for (;;) {
        const s = await h.state();
        if (pred(s)) return s;
        if (Date.now() - start > timeout) {
          throw new Error(`timed out waiting for ${what}; error=${s.error}, busy=${s.busy}`);
        }
        await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));
      }
    },
    /** Starts recording the page's frame gaps (requestAnimationFrame). */
    async watchFrames() {
      await page.evaluate(() => {
        const w = (globalThis.arapGaps = { max: 0, frames: 0, last: performance.now(), on: true });
        const tick = (t) => {
          w.max = Math.max(w.max, t - w.last);
          w.last = t;
          w.frames++;
          if (w.on) requestAnimationFrame(tick);
        };
        requestAnimationFrame((t) => {
          w.last = t;
          requestAnimationFrame(tick);
        });
      });
    },
    /** Stops recording; the largest gap in ms and the frames seen. */
    frameGaps() {
      return page.evaluate(() => {
        const w = globalThis.arapGaps;
        w.on = false;
        return { max: w.max, frames: w.frames };
      });
    },
    /** Waits for `n` animation frames of the page. */
    frames(n) {
      return page.evaluate(
        (n) =>
          new Promise((resolve) => {
            let left = n;
            const tick = () => (--left <= 0 ? resolve() : requestAnimationFrame(tick));
            requestAnimationFrame(tick);
          }),
        n,
      );
    },
    /** Drops a file on the canvas; `contents` is text, or a Buffer for binary files. */
    /** Drops a file on the element `target` (a CSS selector; the canvas unless told). */
    async dropFile(name, contents, target = '#arap-canvas') {
      const base64 = Buffer.isBuffer(contents) ? contents.toString('base64') : null;
      const text = Buffer.isBuffer(contents) ? null : contents;
      await page.evaluate(
        ({ name, text, base64, target }) => {
          const body = base64 === null ? text : Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
          const dt = new DataTransfer();
          dt.items.add(new File([body], name));
          const element = document.querySelector(target);
          for (const type of ['dragenter', 'dragover', 'drop']) {
            element.dispatchEvent(new DragEvent(type, { bubbles: true, cancelable: true, dataTransfer: dt }));
          }
        },
        { name, text, base64, target },
      );
    },
    /** The canvas as decoded RGBA pixels (CSS px = screenshot px at scale 1). */
    async screenshot(name) {
      const png = await page.locator('#arap-canvas').screenshot({ path: path.join(outDir, name) });
      return decodePng(png);
    },
  };
  return h;
}

/** Where handle `h` is, given per-vertex points `points` (screen or rest) and the triangles. */
export function handlePoint(points, triangles, h) {
  if (h.vertex !== undefined) return points[h.vertex];
  const tri = triangles[h.triangle];
  return [0, 1].map((k) => tri.reduce((acc, v, c) => acc + h.bary[c] * points[v][k], 0));
}

export function dist2(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1]);
}

/** The diagonal of the bounding box of `points`. */
export function bboxDiagonal(points) {
  let lo = [Infinity, Infinity];
  let hi = [-Infinity, -Infinity];
  for (const [x, y] of points) {
    lo = [Math.min(lo[0], x), Math.min(lo[1], y)];
    hi = [Math.max(hi[0], x), Math.max(hi[1], y)];
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1]);
}

/** A grid mesh of `cols` x `rows` vertices over [0, w] x [0, h], as OBJ text. */
export function gridObj(cols, rows, w, h) {
  const lines = [`# ${cols} x ${rows} grid`];
  for (let r = 0; r < rows; r++) {
    for (let c = 0; c < cols; c++) lines.push(`v ${(c * w) / (cols - 1)} ${(r * h) / (rows - 1)} 0`);
  }
  for (let r = 0; r + 1 < rows; r++) {
    for (let c = 0; c + 1 < cols; c++) {
      const v = r * cols + c + 1;
      lines.push(`f ${v} ${v + 1} ${v + cols + 1}`, `f ${v} ${v + cols + 1} ${v + cols}`);
    }
  }
  return lines.join('\n') + '\n';
}

/** Decodes an 8-bit RGB/RGBA, non-interlaced PNG (what Chromium and the editor write). */
export function decodePng(buf) {
  assert.equal(buf.readUInt32BE(0), 0x89504e47, 'not a PNG');
  let pos = 8;
  let width, height, colorType, bitDepth, interlace;
  const idat = [];
  while (pos < buf.length) {
    const len = buf.readUInt32BE(pos);
    const type = buf.toString('ascii', pos + 4, pos + 8);
    const data = buf.subarray(pos + 8, pos + 8 + len);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      bitDepth = data[8];
      colorType = data[9];
      interlace = data[12];
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    pos += 12 + len;
  }
  assert.equal(bitDepth, 8, 'PNG bit depth');
  assert.equal(interlace, 0, 'PNG interlace');
  const channels = { 2: 3, 6: 4 }[colorType];
  assert.ok(channels, `PNG colour type ${colorType}`);
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const pixels = Buffer.alloc(height * stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const out = pixels.subarray(y * stride, (y + 1) * stride);
    const prev = y > 0 ? pixels.subarray((y - 1) * stride, y * stride) : Buffer.alloc(stride);
    for (let i = 0; i < stride; i++) {
      const a = i >= channels ? out[i - channels] : 0;
      const b = prev[i];
      const c = i >= channels ? prev[i - channels] : 0;
      let v = line[i];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c;
        const pa = Math.abs(p - a);
        const pb = Math.abs(p - b);
        const pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[i] = v & 0xff;
    }
  }
  return { width, height, channels, pixels };
}

/** The mean RGB of the 3 x 3 pixels around (x, y) of a decoded PNG. */
export function patch(img, x, y) {
  const sum = [0, 0, 0];
  let n = 0;
  for (let dy = -1; dy <= 1; dy++) {
    for (let dx = -1; dx <= 1; dx++) {
      const px = Math.round(x) + dx;
      const py = Math.round(y) + dy;
      if (px < 0 || py < 0 || px >= img.width || py >= img.height) continue;
      const i = (py * img.width + px) * img.channels;
      for (let c = 0; c < 3; c++) sum[c] += img.pixels[i + c];
      n++;
    }
  }
  return sum.map((v) => v / Math.max(n, 1));
}

export function colourDistance(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}

/**
 * A `size` x `size` RGBA PNG: an opaque disc with a striped pattern on a
 * transparent background (compressed fast: the rows repeat a lot).
 */
export function discPng(size) {
  const stride = size * 4 + 1;
  const raw = Buffer.alloc(size * stride);
  const r = 0.45 * size;
  for (let y = 0; y < size; y++) {
    raw[y * stride] = 0;
    for (let x = 0; x < size; x++) {
      const i = y * stride + 1 + x * 4;
      const inside = Math.hypot(x - size / 2, y - size / 2) < r;
      const band = Math.floor((x + y) / Math.max(1, size / 16)) % 2;
      raw[i] = band ? 220 : 40;
      raw[i + 1] = 120;
      raw[i + 2] = band ? 40 : 200;
      raw[i + 3] = inside ? 255 : 0;
    }
  }
  const chunk = (type, data) => {
    const len = Buffer.alloc(4);
    len.writeUInt32BE(data.length);
    const body = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const crc = Buffer.alloc(4);
    crc.writeUInt32BE(zlib.crc32(body));
    return Buffer.concat([len, body, crc]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(size, 0);
  ihdr.writeUInt32BE(size, 4);
  ihdr[8] = 8;
  ihdr[9] = 6;
  return Buffer.concat([
    Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]),
    chunk('IHDR', ihdr),
    chunk('IDAT', zlib.deflateSync(raw, { level: 1 })),
    chunk('IEND', Buffer.alloc(0)),
  ]);
}
