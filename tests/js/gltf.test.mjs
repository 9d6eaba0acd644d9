// Node tests of `arap animate --gltf`: the Khronos validator finds no error
// or warning in the exported .glb files, the morph targets evaluated at every
// key of the weights sampler are the OBJ frames of the same run (to f32
// precision), and a real consumer (glTF-Transform, with the Khronos
// extensions registered) finds the mesh, the texture and the animation.
// Run by `cargo xtask test` (ARAP_BIN = the `arap` binary); the npm packages
// come from tests/js/package-lock.json (`npm ci` in tests/js).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, mkdtempSync, writeFileSync, readdirSync } from 'node:fs';
import { execFileSync } from 'node:child_process';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = join(here, '..', '..');
const arapBin = process.env.ARAP_BIN;
const skip = !arapBin && 'ARAP_BIN not set';

const validator = (await import('gltf-validator')).default;
const { NodeIO } = await import('@gltf-transform/core');
const { KHRONOS_EXTENSIONS } = await import('@gltf-transform/extensions');

const picture = join(root, 'assets', 'character.png');

// ---- OBJ and key frames -------------------------------------------------

function readObj(text) {
  const vertices = [];
  const triangles = [];
  for (const line of text.split('\n')) {
    const fields = line.trim().split(/\s+/);
    if (fields[0] === 'v') vertices.push([Number(fields[1]), Number(fields[2])]);
    if (fields[0] === 'f') {
      const corners = fields.slice(1).map((c) => Number(c.split('/')[0]) - 1);
      // Fan from the first corner, as arap reads faces.
      for (let k = 1; k + 1 < corners.length; k++) triangles.push([corners[0], corners[k], corners[k + 1]]);
    }
  }
  return { vertices, triangles };
}

function keyframesJson(handles, keys, follow) {
  const file = {
    keyframes: keys.map(([time, positions]) => ({
      time,
      handles: handles.map((vertex, h) => ({ vertex, position: positions[h] })),
    })),
  };
  if (follow) file.follow = follow;
  return JSON.stringify(file);
}

/// A mesh of the character picture and three handles: lowest, highest, rightmost vertex.
function setup() {
  const dir = mkdtempSync(join(tmpdir(), 'arap-gltf-'));
  const mesh = join(dir, 'character.obj');
  execFileSync(arapBin, ['mesh-image', picture, '--density', '24', '-o', mesh]);
  const rest = readObj(readFileSync(mesh, 'utf8')).vertices;
  const pick = (key) => rest.reduce((best, p, v) => (key(p) > key(rest[best]) ? v : best), 0);
  const handles = [pick((p) => -p[1]), pick((p) => p[1]), pick((p) => p[0])];
  const at = (h, dx, dy) => [rest[handles[h]][0] + dx, rest[handles[h]][1] + dy];
  return { dir, mesh, rest, handles, at };
}

/// Runs `arap animate` and returns the .glb bytes and the OBJ frames.
function animate(s, name, keysJson, extra) {
  const keys = join(s.dir, `${name}.json`);
  writeFileSync(keys, keysJson);
  const frames = join(s.dir, name);
  const glb = join(s.dir, `${name}.glb`);
  execFileSync(arapBin, ['animate', s.mesh, '--keyframes', keys, '--fps', '12', '-o', frames, '--gltf', glb, ...extra]);
  const objs = readdirSync(frames).filter((f) => f.endsWith('.obj')).sort()
    .map((f) => readObj(readFileSync(join(frames, f), 'utf8')));
  return { bytes: new Uint8Array(readFileSync(glb)), objs };
}

// ---- A GLB read by the specification, without any glTF library ----------

function parseGlb(bytes) {
  const dv = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  assert.equal(dv.getUint32(0, true), 0x46546c67, 'magic "glTF"');
  assert.equal(dv.getUint32(4, true), 2, 'version');
  assert.equal(dv.getUint32(8, true), bytes.byteLength, 'declared length');
  const jsonLength = dv.getUint32(12, true);
  assert.equal(dv.getUint32(16, true), 0x4e4f534a, 'JSON chunk');
  const json = JSON.parse(new TextDecoder().decode(bytes.subarray(20, 20 + jsonLength)));
  const binAt = 20 + jsonLength;
  const binLength = dv.getUint32(binAt, true);
  assert.equal(dv.getUint32(binAt + 4, true), 0x004e4942, 'BIN chunk');
  const bin = new DataView(bytes.buffer, bytes.byteOffset + binAt + 8, binLength);
  const sizes = { SCALAR: 1, VEC2: 2, VEC3: 3 };
  const read = (index) => {
    const a = json.accessors[index];
    const view = json.bufferViews[a.bufferView];
    // Tightly packed float components: no stride, or exactly the element size.
    assert.ok(view.byteStride === undefined || view.byteStride === 4 * sizes[a.type], `stride ${view.byteStride}`);
    const start = (view.byteOffset ?? 0) + (a.byteOffset ?? 0);
    const n = a.count * sizes[a.type];
    const out = new Float64Array(n);
    for (let k = 0; k < n; k++) {
      out[k] = a.componentType === 5126 ? bin.getFloat32(start + 4 * k, true) : bin.getUint32(start + 4 * k, true);
    }
    return out;
  };
  return { json, read };
}

/// What a viewer shows at `time`: rest + Σ weight · target, with the weights of the STEP key at or before it.
function positionsAt(glb, time) {
  const primitive = glb.json.meshes[0].primitives[0];
  const rest = glb.read(primitive.attributes.POSITION);
  const sampler = glb.json.animations[0].samplers[0];
  const times = glb.read(sampler.input);
  const weights = glb.read(sampler.output);
  const targets = primitive.targets;
  let key = 0;
  while (key + 1 < times.length && times[key + 1] <= time) key++;
  const out = Float64Array.from(rest);
  targets.forEach((target, t) => {
    const w = weights[key * targets.length + t];
    if (w === 0) return;
    const d = glb.read(target.POSITION);
    for (let k = 0; k < out.length; k++) out[k] += w * d[k];
  });
  return out;
}

/// Every key of the sampler shows the OBJ frame of the same index, corner by corner, to f32 precision.
function assertKeysAreTheFrames(glb, objs, fps) {
  const sampler = glb.json.animations[0].samplers[0];
  assert.equal(sampler.interpolation, 'STEP');
  const channel = glb.json.animations[0].channels[0];
  assert.deepEqual(channel.target, { node: 0, path: 'weights' });
  const times = glb.read(sampler.input);
  assert.equal(times.length, objs.length, 'one key per OBJ frame');
  const indices = glb.read(glb.json.meshes[0].primitives[0].indices);
  const rest = glb.read(glb.json.meshes[0].primitives[0].attributes.POSITION);
  let scale = 0;
  for (const { vertices } of objs) for (const [x, y] of vertices) scale = Math.max(scale, Math.abs(x), Math.abs(y));
  // f32 rest plus f32 displacement: two roundings of at most 2^-24 of the largest coordinate each.
  const tolerance = 2 ** -22 * scale;
  let moved = 0;
  objs.forEach(({ vertices, triangles }, k) => {
    assert.equal(times[k], Math.fround(k / fps), `time of key ${k}`);
    const shown = positionsAt(glb, times[k]);
    assert.equal(indices.length, 3 * triangles.length);
    let worst = 0;
    triangles.forEach((tri, t) => tri.forEach((v, c) => {
      const g = indices[3 * t + c];
      worst = Math.max(worst, Math.abs(shown[3 * g] - vertices[v][0]), Math.abs(shown[3 * g + 1] - vertices[v][1]));
      assert.equal(shown[3 * g + 2], 0);
      moved = Math.max(moved, Math.hypot(shown[3 * g] - rest[3 * g], shown[3 * g + 1] - rest[3 * g + 1]));
    }));
    assert.ok(worst <= tolerance, `key ${k}: ${worst} from the OBJ frame (tolerance ${tolerance})`);
  });
  assert.ok(moved > 10, `the animation moves (${moved} px at most)`);
}

async function assertValid(bytes, name) {
  const report = await validator.validateBytes(bytes, { uri: name, maxIssues: 50 });
  const problems = report.issues.messages.filter((m) => m.severity <= 1);
  assert.equal(report.issues.numErrors, 0, `${name}: ${JSON.stringify(problems)}`);
  assert.equal(report.issues.numWarnings, 0, `${name}: ${JSON.stringify(problems)}`);
  assert.equal(report.info.animationCount, 1);
  return report;
}

// ---- The tests ------------------------------------------------------------

test('a textured export with held frames: valid, the keys are the OBJ frames, repeats share targets', { skip }, async () => {
  const s = setup();
  const keys = [
    [0.0, [s.at(0, 0, 0), s.at(1, 0, 0), s.at(2, 0, 0)]],
    [0.5, [s.at(0, 0, 0), s.at(1, -60, -20), s.at(2, 40, 80)]],
    [1.0, [s.at(0, 10, 0), s.at(1, 50, -10), s.at(2, -20, 30)]],
    // Two more keys at the same pose: Catmull-Rom holds still from 1.25 s on.
    [1.25, [s.at(0, 10, 0), s.at(1, 50, -10), s.at(2, -20, 30)]],
    [2.0, [s.at(0, 10, 0), s.at(1, 50, -10), s.at(2, -20, 30)]],
  ];
  const { bytes, objs } = animate(s, 'held', keyframesJson(s.handles, keys), ['--texture', picture]);
  assert.equal(objs.length, 25);
  await assertValid(bytes, 'held.glb');
  const glb = parseGlb(bytes);
  assertKeysAreTheFrames(glb, objs, 12);
  const targets = glb.json.meshes[0].primitives[0].targets.length;
  // Frames 15 (1.25 s) to 24 are one target.
  assert.equal(targets, 16, `${targets} targets for 25 frames`);
  assert.equal(glb.json.meshes[0].extras.targetNames[15], 'frame_0015');
  const material = glb.json.materials[0];
  assert.equal(material.alphaMode, 'BLEND');
  assert.equal(material.doubleSided, true);
  assert.ok(material.extensions.KHR_materials_unlit);
  assert.equal(glb.json.images[0].mimeType, 'image/png');
});

test('an untextured export with follow-through: valid, and the keys are the OBJ frames', { skip }, async () => {
  const s = setup();
  const keys = [
    [0.0, [s.at(0, 0, 0), s.at(1, 0, 0), s.at(2, 0, 0)]],
    [0.5, [s.at(0, 0, 0), s.at(1, -60, -20), s.at(2, 0, 0)]],
    [1.5, [s.at(0, 0, 0), s.at(1, -60, -20), s.at(2, 0, 0)]],
  ];
  // The rightmost handle trails the highest one.
  const follow = [{ handle: 2, leader: 1, delay: 0.25, damping: 0.4, frequency: 1.5 }];
  const { bytes, objs } = animate(s, 'follow', keyframesJson(s.handles, keys, follow), []);
  await assertValid(bytes, 'follow.glb');
  const glb = parseGlb(bytes);
  assertKeysAreTheFrames(glb, objs, 12);
  assert.equal(glb.json.meshes[0].primitives[0].attributes.TEXCOORD_0, undefined);
  assert.equal(glb.json.textures, undefined);
  assert.equal(glb.json.materials[0].alphaMode, 'OPAQUE');
  // The follower waits for its delay, then swings on after its leader stopped at 0.5 s.
  const follower = (k) => objs[k].vertices[s.handles[2]];
  const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);
  assert.ok(distance(follower(2), s.at(2, 0, 0)) < 1e-3, 'still before the delay (frame 2 is at 0.17 s)');
  assert.ok(distance(follower(12), follower(9)) > 1, 'the follower swings on after its leader stops');
});

test('glTF-Transform loads the export and finds the mesh, the texture and the animation', { skip }, async () => {
  const s = setup();
  const keys = [
    [0.0, [s.at(0, 0, 0), s.at(1, 0, 0), s.at(2, 0, 0)]],
    [1.0, [s.at(0, 20, 0), s.at(1, -40, -20), s.at(2, 30, 60)]],
  ];
  const { bytes, objs } = animate(s, 'consumer', keyframesJson(s.handles, keys), ['--texture', picture]);
  const io = new NodeIO().registerExtensions(KHRONOS_EXTENSIONS);
  const doc = await io.readBinary(bytes);
  const docRoot = doc.getRoot();
  assert.deepEqual(docRoot.listExtensionsUsed().map((e) => e.extensionName), ['KHR_materials_unlit']);

  const [mesh] = docRoot.listMeshes();
  const [primitive] = mesh.listPrimitives();
  const position = primitive.getAttribute('POSITION');
  assert.ok(position.getCount() >= objs[0].vertices.length - 1, 'every used vertex, seams split');
  assert.ok(primitive.getAttribute('TEXCOORD_0'));
  assert.equal(primitive.getIndices().getCount(), 3 * objs[0].triangles.length);
  assert.equal(primitive.listTargets().length, objs.length, 'every frame of a moving animation is a target');
  assert.equal(mesh.getWeights().length, objs.length);

  const material = primitive.getMaterial();
  assert.ok(material.getExtension('KHR_materials_unlit'), 'unlit');
  assert.equal(material.getAlphaMode(), 'BLEND');
  assert.equal(material.getDoubleSided(), true);
  const texture = material.getBaseColorTexture();
  assert.ok(texture, 'a base colour texture');
  assert.equal(texture.getMimeType(), 'image/png');
  const png = readFileSync(picture);
  assert.deepEqual(texture.getSize(), [png.readUInt32BE(16), png.readUInt32BE(20)], 'the picture\'s size');

  const [animation] = docRoot.listAnimations();
  const [channel] = animation.listChannels();
  assert.equal(channel.getTargetPath(), 'weights');
  assert.equal(channel.getTargetNode().getMesh(), mesh);
  const sampler = channel.getSampler();
  assert.equal(sampler.getInterpolation(), 'STEP');
  assert.equal(sampler.getInput().getCount(), objs.length);
  assert.equal(sampler.getOutput().getCount(), objs.length * objs.length);
  assert.ok(Math.abs(sampler.getInput().getMax([])[0] - 1.0) < 1e-6, 'the last key at 1 s');

  // The last frame through glTF-Transform's accessors equals the hand-read one.
  const last = objs.length - 1;
  const ours = positionsAt(parseGlb(bytes), sampler.getInput().getArray()[last]);
  const target = primitive.listTargets()[last].getAttribute('POSITION').getArray();
  const rest = position.getArray();
  for (let k = 0; k < rest.length; k++) assert.ok(Math.abs(rest[k] + target[k] - ours[k]) < 1e-3);
});
