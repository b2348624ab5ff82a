// What the face detector gives photographs of people at our renders' framing, upright and rolled
// as far as the head-tilt AUs roll our head, and what it gives our neutral render rolled the
// same: the yardstick for a tilted head's score (tools/fidelity/README.md).
//
//   node tools/fidelity/photo_baseline.mjs --neutral renders/front/01_neutral.png --rolls 40,-40 \
//       [--photos DIR] [--modules M] -o baseline.json
//
// The photographs are face-api.js's own demo pictures (groups of people, in the npm package's
// demo/ folder), unless --photos names a folder of JPEG or PNG files. Every face the detector
// finds there with a score of 0.5 or more and eyes at least 50 pixels apart is cut out so that its
// eyes lie as far apart, as a share of the image, as the neutral render's do, turned upright by
// the line through its eyes, and scored again at each roll. Positive rolls turn the image the way
// a positive head roll (AU 55) turns our head.

import fs from 'node:fs';
import path from 'node:path';

import { defaultModulesDir, requireFrom } from './packages.mjs';

const tool = 'photo_baseline.mjs';
const outputSize = 640;
const minFaceScore = 0.5;
const minEyeDistance = 50;

function fail(message) {
  console.error(`${tool}: ${message}`);
  process.exit(2);
}

function parseArgs(argv) {
  const options = { modules: defaultModulesDir };
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    const value = () => {
      if (i + 1 >= argv.length) fail(`${arg} needs a value`);
      return argv[++i];
    };
    if (arg === '--neutral') options.neutral = value();
    else if (arg === '--rolls') options.rolls = value();
    else if (arg === '--photos') options.photos = value();
    else if (arg === '--modules') options.modules = value();
    else if (arg === '-o') options.output = value();
    else fail(`unknown argument '${arg}'`);
  }
  if (!options.neutral || !options.output) fail('give --neutral PNG and -o OUT.json');
  const rolls = (options.rolls ?? '').split(',').filter((s) => s.trim() !== '').map(Number);
  if (rolls.some((r) => !Number.isFinite(r) || Math.abs(r) > 90)) fail(`--rolls '${options.rolls}': degrees, -90 to 90, comma-separated`);
  options.angles = [0, ...rolls.filter((r) => r !== 0)];
  return options;
}

function loadPackages(modulesDir) {
  const require = requireFrom(modulesDir, '@vladmandic/face-api', tool);
  requireFrom(modulesDir, 'pngjs', tool);
  requireFrom(modulesDir, 'jpeg-js', tool);
  const faceApiDir = path.dirname(require.resolve('@vladmandic/face-api/package.json'));
  return {
    faceapi: require(path.join(faceApiDir, 'dist', 'face-api.node-wasm.js')),
    PNG: require('pngjs').PNG,
    jpeg: require('jpeg-js'),
    modelDir: path.join(faceApiDir, 'model'),
    demoDir: path.join(faceApiDir, 'demo'),
  };
}

/// { width, height, data: RGBA bytes } from a PNG or JPEG file.
function readImage(packages, file) {
  const bytes = fs.readFileSync(file);
  if (/\.png$/i.test(file)) {
    const png = packages.PNG.sync.read(bytes);
    return { width: png.width, height: png.height, data: png.data };
  }
  const decoded = packages.jpeg.decode(bytes, { useTArray: true, formatAsRGBA: true, maxMemoryUsageInMB: 1024 });
  return { width: decoded.width, height: decoded.height, data: decoded.data };
}

function tensor(faceapi, image) {
  const rgb = new Int32Array(image.width * image.height * 3);
  for (let i = 0; i < image.width * image.height; ++i) {
    rgb[i * 3] = image.data[i * 4];
    rgb[i * 3 + 1] = image.data[i * 4 + 1];
    rgb[i * 3 + 2] = image.data[i * 4 + 2];
  }
  return faceapi.tf.tensor3d(rgb, [image.height, image.width, 3], 'int32');
}

const mean = (points) => points.reduce((a, p) => ({ x: a.x + p.x / points.length, y: a.y + p.y / points.length }), { x: 0, y: 0 });

/// Eye distance, the landmarks' centre and the eye line's angle (degrees, + when the right-hand
/// eye in the picture is the lower) of a detected face.
function geometry(face) {
  const left = mean(face.landmarks.getLeftEye());
  const right = mean(face.landmarks.getRightEye());
  const centre = mean(face.landmarks.positions);
  return {
    eyes: Math.hypot(right.x - left.x, right.y - left.y),
    centre,
    roll: (Math.atan2(right.y - left.y, right.x - left.x) * 180) / Math.PI,
  };
}

/// A size x size cut of `image` round `centre`, `span` source pixels wide, turned by `degrees`
/// (bilinear; beyond the picture its nearest edge).
function cut(image, centre, span, size, degrees) {
  const out = new Uint8Array(size * size * 4);
  const a = (degrees * Math.PI) / 180;
  const c = Math.cos(a);
  const s = Math.sin(a);
  const scale = span / size;
  const at = (x, y, k) => image.data[(y * image.width + x) * 4 + k];
  for (let y = 0; y < size; ++y) {
    for (let x = 0; x < size; ++x) {
      const dx = (x - size / 2) * scale;
      const dy = (y - size / 2) * scale;
      const sx = Math.max(0, Math.min(image.width - 1.001, centre.x + c * dx + s * dy));
      const sy = Math.max(0, Math.min(image.height - 1.001, centre.y - s * dx + c * dy));
      const x0 = Math.floor(sx);
      const y0 = Math.floor(sy);
      const fx = sx - x0;
      const fy = sy - y0;
      const to = (y * size + x) * 4;
      for (let k = 0; k < 3; ++k) {
        const top = at(x0, y0, k) * (1 - fx) + at(x0 + 1, y0, k) * fx;
        const bottom = at(x0, y0 + 1, k) * (1 - fx) + at(x0 + 1, y0 + 1, k) * fx;
        out[to + k] = Math.round(top * (1 - fy) + bottom * fy);
      }
      out[to + 3] = 255;
    }
  }
  return { width: size, height: size, data: out };
}

async function main() {
  const options = parseArgs(process.argv.slice(2));
  const packages = loadPackages(options.modules);
  const { faceapi } = packages;
  await faceapi.tf.setBackend('wasm');
  await faceapi.tf.ready();
  await faceapi.nets.ssdMobilenetv1.loadFromDisk(packages.modelDir);
  await faceapi.nets.faceLandmark68Net.loadFromDisk(packages.modelDir);
  const detector = new faceapi.SsdMobilenetv1Options({ minConfidence: 0.05 });

  const detectAll = async (image) => {
    const t = tensor(faceapi, image);
    try {
      return await faceapi.detectAllFaces(t, detector).withFaceLandmarks();
    } finally {
      t.dispose();
    }
  };
  const bestScore = async (image) => {
    const t = tensor(faceapi, image);
    try {
      const found = await faceapi.detectSingleFace(t, detector);
      return found ? Math.round(found.score * 10000) / 10000 : 0;
    } finally {
      t.dispose();
    }
  };

  const neutral = readImage(packages, options.neutral);
  const [ours] = await detectAll(neutral);
  if (!ours) fail(`no face found in ${options.neutral}`);
  const reference = geometry(ours);
  const eyeShare = reference.eyes / neutral.width;
  // Every face is cut at the neutral render's framing: eyes eyeShare of the width apart.
  const scoresAt = async (image, g) => {
    const scores = [];
    for (const angle of options.angles) {
      // Less the eye line's own angle: upright first, then rolled.
      scores.push(await bestScore(cut(image, g.centre, g.eyes / eyeShare, outputSize, angle - g.roll)));
    }
    return scores;
  };

  const photoDir = options.photos ?? packages.demoDir;
  if (!fs.existsSync(photoDir)) fail(`no folder ${photoDir}`);
  const files = fs
    .readdirSync(photoDir)
    .filter((f) => /\.(jpe?g|png)$/i.test(f) && (options.photos || /^sample\d+\.jpg$/.test(f)))
    .sort();
  if (files.length === 0) fail(`no photographs in ${photoDir}`);
  const photos = [];
  for (const file of files) {
    let image;
    try {
      image = readImage(packages, path.join(photoDir, file));
    } catch (error) {
      fail(`cannot read ${path.join(photoDir, file)}: ${error.message}`);
    }
    const faces = await detectAll(image);
    for (const [index, face] of faces.entries()) {
      const g = geometry(face);
      if (face.detection.score < minFaceScore || g.eyes < minEyeDistance) continue;
      photos.push({
        file,
        face: index,
        eyes_px: Math.round(g.eyes),
        roll: Math.round(g.roll),
        scores: await scoresAt(image, g),
      });
    }
  }
  if (photos.length === 0) fail(`no face in ${photoDir} large enough (eyes ${minEyeDistance} px apart)`);
  const result = {
    angles: options.angles,
    framing: { size: outputSize, eye_share: Math.round(eyeShare * 1000) / 1000 },
    neutral: { file: options.neutral, scores: await scoresAt(neutral, reference) },
    photos,
  };
  fs.writeFileSync(options.output, JSON.stringify(result, null, 1) + '\n');
  console.log(`${tool}: ${photos.length} faces in ${files.length} photographs, rolls ${options.angles.join(', ')}`);
}

main().catch((error) => {
  console.error(`${tool}: ${error.stack || error}`);
  process.exit(1);
});
