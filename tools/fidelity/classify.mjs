#!/usr/bin/env node
// Reads PNG renders with face-api.js (a detector, 68 landmarks and an expression net trained on
// photographs of people) and prints one JSON line per image:
//   {"file", "detected", "score", "expressions": {label: prob}, "top", "top_prob"}
// The packages live outside the repo (make fidelity installs them into the build folder), so
// they are loaded from a node_modules folder given by --modules or FIDELITY_MODULES.
//
// Usage: node tools/fidelity/classify.mjs [--modules DIR] [--min-confidence X] IMAGE.png...

import fs from 'node:fs';
import path from 'node:path';

import { defaultModulesDir, requireFrom } from './packages.mjs';

// Low enough that a face the detector doubts is still classified; its score says how much it
// doubted (photographs of people score above 0.9).
const defaultMinConfidence = 0.05;

function usage(message) {
  if (message) console.error(`classify.mjs: ${message}`);
  console.error('usage: node tools/fidelity/classify.mjs [--modules DIR] [--min-confidence X] IMAGE.png...');
  console.error('  --modules DIR       node_modules holding @vladmandic/face-api, @tensorflow/tfjs,');
  console.error('                      @tensorflow/tfjs-backend-wasm and pngjs (default: $FIDELITY_MODULES,');
  console.error('                      else build/fidelity/node_modules of this repo)');
  console.error('  --min-confidence X  detector threshold in (0, 1), default ' + defaultMinConfidence);
  process.exit(2);
}

function parseArgs(argv) {
  const options = {
    modules: defaultModulesDir,
    minConfidence: defaultMinConfidence,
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
    } else if (arg.startsWith('--')) usage(`unknown option '${arg}'`);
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

function readRgbTensor(faceapi, PNG, file) {
  const png = PNG.sync.read(fs.readFileSync(file));
  const pixels = png.width * png.height;
  const rgb = new Int32Array(pixels * 3);
  for (let i = 0; i < pixels; ++i) {
    rgb[i * 3] = png.data[i * 4];
    rgb[i * 3 + 1] = png.data[i * 4 + 1];
    rgb[i * 3 + 2] = png.data[i * 4 + 2];
  }
  return faceapi.tf.tensor3d(rgb, [png.height, png.width, 3], 'int32');
}

const round = (x) => Math.round(x * 10000) / 10000;

async function classify(faceapi, PNG, options, file) {
  const image = readRgbTensor(faceapi, PNG, file);
  try {
    const result = await faceapi
      .detectSingleFace(image, new faceapi.SsdMobilenetv1Options({ minConfidence: options.minConfidence }))
      .withFaceLandmarks()
      .withFaceExpressions();
    if (!result) return { file, detected: false, score: 0, expressions: {}, top: null, top_prob: 0 };
    const expressions = {};
    let top = null;
    for (const [label, prob] of Object.entries(result.expressions)) {
      expressions[label] = round(prob);
      if (top === null || prob > result.expressions[top]) top = label;
    }
    return {
      file,
      detected: true,
      score: round(result.detection.score),
      expressions,
      top,
      top_prob: round(result.expressions[top]),
    };
  } finally {
    image.dispose();
  }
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
