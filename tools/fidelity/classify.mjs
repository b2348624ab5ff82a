#!/usr/bin/env node
// Reads PNG renders with face-api.js (a detector, 68 landmarks and an expression net trained on
// photographs of people) and prints one JSON line per image:
//   {"file", "detected", "score", "expressions": {label: prob}, "top", "top_prob"}
// With --mirror each image is read flipped left-right too ("mirror_score", "mirror_top"): a
// detector indifferent to which way a face is turned would score both alike, so the gap between
// them is the detector's own bias, not the face's.
// The packages live outside the repo (make fidelity installs them into the build folder), so
// they are loaded from a node_modules folder given by --modules or FIDELITY_MODULES.
//
// Usage: node tools/fidelity/classify.mjs [--modules DIR] [--min-confidence X] [--mirror] IMAGE.png...

import fs from 'node:fs';
import path from 'node:path';

import { defaultModulesDir, requireFrom } from './packages.mjs';

// Low enough that a face the detector doubts is still classified; its score says how much it
// doubted (photographs of people score above 0.9).
const defaultMinConfidence = 0.05;

function usage(message) {
  if (message) console.error(`classify.mjs: ${message}`);
  console.error('usage: node tools/fidelity/classify.mjs [--modules DIR] [--min-confidence X] [--mirror] IMAGE.png...');
  console.error('  --modules DIR       node_modules holding @vladmandic/face-api, @tensorflow/tfjs,');
  console.error('                      @tensorflow/tfjs-backend-wasm and pngjs (default: $FIDELITY_MODULES,');
  console.error('                      else build/fidelity/node_modules of this repo)');
  console.error('  --min-confidence X  detector threshold in (0, 1), default ' + defaultMinConfidence);
  console.error('  --mirror            read each image flipped left-right too (mirror_score, mirror_top)');
  process.exit(2);
}

function parseArgs(argv) {
  const options = {
    modules: defaultModulesDir,
    minConfidence: defaultMinConfidence,
    mirror: false,
    files: [],
  };
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    if (arg === '--help' || arg === '-h') usage();
    else if (arg === '--modules') {
      if (i + 1 >= argv.length) usage('--modules needs a folder');
      options.modules = argv[++i];
    } else if (arg === '--min-confidence') {
      const value = Number(argv[++i]);
      if (!(value > 0 && value < 1)) usage(`--min-confidence must be a number in (0, 1), got '${argv[i]}'`);
      options.minConfidence = value;
    } else if (arg === '--mirror') options.mirror = true;
    else if (arg.startsWith('--')) usage(`unknown option '${arg}'`);
    else options.files.push(arg);
  }
  if (options.files.length === 0) usage('no images given');
  return options;
}

function loadPackages(modulesDir) {
  const require = requireFrom(modulesDir, '@vladmandic/face-api', 'classify.mjs');
  requireFrom(modulesDir, 'pngjs', 'classify.mjs');
  const faceApiDir = path.dirname(require.resolve('@vladmandic/face-api/package.json'));
  const faceapi = require(path.join(faceApiDir, 'dist', 'face-api.node-wasm.js'));
  const { PNG } = require('pngjs');
  return { faceapi, PNG, modelDir: path.join(faceApiDir, 'model') };
}

// The image as an RGB tensor; `mirror` flips it left-right.
function rgbTensor(faceapi, png, mirror) {
  const { width, height } = png;
  const rgb = new Int32Array(width * height * 3);
  for (let y = 0; y < height; ++y) {
    for (let x = 0; x < width; ++x) {
      const from = (y * width + (mirror ? width - 1 - x : x)) * 4;
      const to = (y * width + x) * 3;
      rgb[to] = png.data[from];
      rgb[to + 1] = png.data[from + 1];
      rgb[to + 2] = png.data[from + 2];
    }
  }
  return faceapi.tf.tensor3d(rgb, [height, width, 3], 'int32');
}

const round = (x) => Math.round(x * 10000) / 10000;

async function read(faceapi, options, image) {
  const result = await faceapi
    .detectSingleFace(image, new faceapi.SsdMobilenetv1Options({ minConfidence: options.minConfidence }))
    .withFaceLandmarks()
    .withFaceExpressions();
  if (!result) return { detected: false, score: 0, expressions: {}, top: null, top_prob: 0 };
  const expressions = {};
  let top = null;
  for (const [label, prob] of Object.entries(result.expressions)) {
    expressions[label] = round(prob);
    if (top === null || prob > result.expressions[top]) top = label;
  }
  return {
    detected: true,
    score: round(result.detection.score),
    expressions,
    top,
    top_prob: round(result.expressions[top]),
  };
}

async function classify(faceapi, PNG, options, file) {
  const png = PNG.sync.read(fs.readFileSync(file));
  const views = options.mirror ? [false, true] : [false];
  const results = [];
  for (const mirror of views) {
    const image = rgbTensor(faceapi, png, mirror);
    try {
      results.push(await read(faceapi, options, image));
    } finally {
      image.dispose();
    }
  }
  const line = { file, ...results[0] };
  if (options.mirror) {
    line.mirror_score = results[1].score;
    line.mirror_top = results[1].top;
  }
  return line;
}

async function main() {
  const options = parseArgs(process.argv.slice(2));
  for (const file of options.files) {
    if (!fs.existsSync(file)) usage(`no such image '${file}'`);
  }
  const { faceapi, PNG, modelDir } = loadPackages(options.modules);
  await faceapi.tf.setBackend('wasm');
  await faceapi.tf.ready();
  await faceapi.nets.ssdMobilenetv1.loadFromDisk(modelDir);
  await faceapi.nets.faceLandmark68Net.loadFromDisk(modelDir);
  await faceapi.nets.faceExpressionNet.loadFromDisk(modelDir);
  let failed = false;
  for (const file of options.files) {
    try {
      console.log(JSON.stringify(await classify(faceapi, PNG, options, file)));
    } catch (error) {
      console.error(`classify.mjs: cannot read '${file}' as a PNG: ${error.message}`);
      failed = true;
    }
  }
  process.exit(failed ? 1 : 0);
}

main().catch((error) => {
  console.error(`classify.mjs: ${error.stack || error}`);
  process.exit(1);
});
