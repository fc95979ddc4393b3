// Plays glTF/GLB files in three.js, as a web page would: GLTFLoader, then one AnimationMixer per clip.
// Reads one JSON request per line on stdin: {"path": FILE, "times": {"<animation index>": [t, ...]}}
// and writes one JSON line per request on stdout:
// {"path": FILE, "animations": [{"index": i, "name": ..., "tracks": [{"node": glTF node index,
//   "path": "rotation"|"translation"|"scale"|"weights", "values": [[...] per time]}]}]}
// or {"path": FILE, "error": MESSAGE}. A long-running process, so Node and three load once per session.
//
// No DOM: GLTFLoader.parse runs in Node on an ArrayBuffer. Images and textures would need one (image
// decoding goes through HTMLImageElement or createImageBitmap), so they are stripped from the JSON before
// parsing: they have no part in animation. Everything else (nodes, meshes, morph targets, skins) is kept.
import fs from "node:fs";
import path from "node:path";
import readline from "node:readline";
import * as THREE from "three";
import { GLTFLoader } from "three/addons/loaders/GLTFLoader.js";

const GLB_MAGIC = 0x46546c67;
const CHUNK_JSON = 0x4e4f534a;
const CHUNK_BIN = 0x004e4942;
const TEXTURE_EXTENSIONS = ["KHR_texture_basisu", "EXT_texture_webp", "EXT_texture_avif", "KHR_texture_transform"];

// console.warn/log from three go to stderr, never into the JSON stream on stdout.
console.log = (...args) => process.stderr.write(args.join(" ") + "\n");

function splitGlb(bytes) {
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  if (view.getUint32(0, true) !== GLB_MAGIC) throw new Error("not a GLB");
  let offset = 12;
  let json = null;
  let bin = null;
  while (offset + 8 <= bytes.byteLength) {
    const length = view.getUint32(offset, true);
    const type = view.getUint32(offset + 4, true);
    const data = bytes.subarray(offset + 8, offset + 8 + length);
    if (type === CHUNK_JSON && json === null) json = JSON.parse(new TextDecoder().decode(data));
    else if (type === CHUNK_BIN && bin === null) bin = data;
    offset += 8 + length;
  }
  return { json, bin };
}

function stripTextures(value) {
  if (Array.isArray(value)) value.forEach(stripTextures);
  else if (value && typeof value === "object") {
    for (const key of Object.keys(value)) {
      if (/Texture$/.test(key)) delete value[key];
      else stripTextures(value[key]);
    }
  }
}

// One GLB in memory: the (texture-free) JSON, all buffers joined into its BIN chunk (views rebased), so
// GLTFLoader never fetches anything.
function loadableGlb(file) {
  const bytes = new Uint8Array(fs.readFileSync(file));
  let json;
  let glbBin = null;
  if (bytes.byteLength >= 4 && new DataView(bytes.buffer).getUint32(0, true) === GLB_MAGIC) {
    ({ json, bin: glbBin } = splitGlb(bytes));
  } else {
    json = JSON.parse(new TextDecoder().decode(bytes));
  }
  const parts = (json.buffers || []).map((buffer) => {
    if (buffer.uri === undefined) return glbBin;
    if (buffer.uri.startsWith("data:")) return new Uint8Array(Buffer.from(buffer.uri.split(",", 2)[1], "base64"));
    return new Uint8Array(fs.readFileSync(path.resolve(path.dirname(file), decodeURIComponent(buffer.uri))));
  });
  const offsets = [];
  let total = 0;
  for (const part of parts) {
    offsets.push(total);
    total += Math.ceil(part.byteLength / 4) * 4;
  }
  let bin = null;
  if (parts.length) {
    bin = new Uint8Array(total);
    parts.forEach((part, i) => bin.set(part, offsets[i]));
    for (const view of json.bufferViews || []) {
      view.byteOffset = (view.byteOffset || 0) + offsets[view.buffer];
      view.buffer = 0;
    }
    json.buffers = [{ byteLength: total }];
  }
  delete json.images;
  delete json.textures;
  delete json.samplers;
  stripTextures(json.materials || []);
  for (const key of ["extensionsUsed", "extensionsRequired"]) {
    if (json[key]) json[key] = json[key].filter((e) => !TEXTURE_EXTENSIONS.includes(e));
  }
  const text = new TextEncoder().encode(JSON.stringify(json));
  const jsonLength = Math.ceil(text.byteLength / 4) * 4;
  const binLength = bin ? Math.ceil(bin.byteLength / 4) * 4 : 0;
  const glbLength = 12 + 8 + jsonLength + (bin ? 8 + binLength : 0);
  const out = new Uint8Array(glbLength);
  const view = new DataView(out.buffer);
  view.setUint32(0, GLB_MAGIC, true);
  view.setUint32(4, 2, true);
  view.setUint32(8, glbLength, true);
  view.setUint32(12, jsonLength, true);
  view.setUint32(16, CHUNK_JSON, true);
  out.fill(0x20, 20, 20 + jsonLength);
  out.set(text, 20);
  if (bin) {
    view.setUint32(20 + jsonLength, binLength, true);
    view.setUint32(24 + jsonLength, CHUNK_BIN, true);
    out.set(bin, 28 + jsonLength);
  }
  return out.buffer;
}

function parse(buffer) {
  return new Promise((resolve, reject) => new GLTFLoader().parse(buffer, "", resolve, reject));
}

const PATHS = { quaternion: "rotation", position: "translation", scale: "scale", morphTargetInfluences: "weights" };

function nodeIndexOf(parser, object) {
  // A multi-primitive mesh's primitives are children of the node's Group: climb to the glTF node.
  for (let o = object; o; o = o.parent) {
    const association = parser.associations.get(o);
    if (association && association.nodes !== undefined) return association.nodes;
  }
  return null;
}

function read(object, property) {
  const value = object[property];
  return property === "morphTargetInfluences" ? Array.from(value) : value.toArray();
}

async function play(request) {
  const gltf = await parse(loadableGlb(request.path));
  const root = new THREE.Group();
  for (const scene of gltf.scenes) root.add(scene);
  const animations = [];
  for (const [key, times] of Object.entries(request.times)) {
    const index = Number(key);
    const clip = gltf.animations[index];
    const mixer = new THREE.AnimationMixer(root);
    const action = mixer.clipAction(clip);
    // Play once and hold the end, as glTF says (clamp); the default LoopRepeat would wrap to 0 at the end.
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    const tracks = [];
    const seen = new Set();
    for (const track of clip.tracks) {
      const parsed = THREE.PropertyBinding.parseTrackName(track.name);
      const object = THREE.PropertyBinding.findNode(root, parsed.nodeName);
      if (!object) continue; // a node outside every scene: three binds nothing, there is nothing to play
      const node = nodeIndexOf(gltf.parser, object);
      const id = `${node}/${parsed.propertyName}`;
      if (node === null || seen.has(id)) continue;
      seen.add(id);
      tracks.push({ node, path: PATHS[parsed.propertyName], object, property: parsed.propertyName, values: [] });
    }
    for (const t of times) {
      // reset(): reaching the end pauses a LoopOnce action (clampWhenFinished), which would freeze it there.
      action.reset();
      mixer.setTime(t);
      for (const track of tracks) track.values.push(read(track.object, track.property));
    }
    mixer.stopAllAction(); // restores the original pose before the next clip binds
    mixer.uncacheRoot(root);
    animations.push({
      index,
      name: clip.name,
      tracks: tracks.map(({ node, path: p, values }) => ({ node, path: p, values })),
    });
  }
  return { path: request.path, animations };
}

const queue = [];
let busy = false;
async function drain() {
  if (busy) return;
  busy = true;
  while (queue.length) {
    const request = queue.shift();
    let reply;
    try {
      reply = await play(request);
    } catch (err) {
      reply = { path: request.path, error: String(err && err.stack ? err.stack : err) };
    }
    process.stdout.write(JSON.stringify(reply) + "\n");
  }
  busy = false;
}

process.on("unhandledRejection", (err) => process.stderr.write(`play.js: ${err && err.stack ? err.stack : err}\n`));

readline.createInterface({ input: process.stdin }).on("line", (line) => {
  if (line.trim()) {
    queue.push(JSON.parse(line));
    drain();
  }
});
