#!/usr/bin/env node
// The steps of make fidelity (tools/fidelity/run.sh) that are not rendering or classifying:
//   stimuli  --data-dir D --out-dir W          W/expressions.txt, W/single_aus.txt and W/single_au_series.txt for render --batch
//   labels   --classified F --out-dir W        W/sheet_<view>.txt: the expressions labelled with what was read
//   stack    --modules M -o OUT A.png B.png...  the contact sheets one under another
//   markdown --classified F --data-dir D --renders R --meta META.json -o docs/fidelity.md
// Images are matched to stimuli by the names render --batch gives them (NN_LABEL.png).

import fs from 'node:fs';
import path from 'node:path';

import { defaultModulesDir, requireFrom } from './packages.mjs';

const tool = 'report.mjs';

// The basic expressions by their names in data/expressions.json, and the face-api.js label a
// person showing each would be read as.
const expectedLabel = {
  neutral: 'neutral',
  happiness: 'happy',
  sadness: 'sad',
  anger: 'angry',
  fear: 'fearful',
  disgust: 'disgusted',
  surprise: 'surprised',
};
const views = ['front', 'three-quarter'];
const detectorGoal = 0.8;
// FACS intensities below E, at which every single AU is rendered as well (renders/au_series).
const lowerIntensities = ['A', 'B', 'C', 'D'];

function fail(message) {
  console.error(`${tool}: ${message}`);
  process.exit(1);
}

function parseArgs(argv) {
  const options = { files: [] };
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    if (arg === '-o' || arg.startsWith('--')) {
      if (i + 1 >= argv.length) fail(`${arg} needs a value`);
      options[arg === '-o' ? 'output' : arg.slice(2)] = argv[++i];
    } else options.files.push(arg);
  }
  return options;
}

function need(options, name) {
  if (!options[name]) fail(`--${name} is missing`);
  return options[name];
}

function readJson(file) {
  try {
    return JSON.parse(fs.readFileSync(file, 'utf8'));
  } catch (error) {
    fail(`cannot read ${file}: ${error.message}`);
  }
}

/// The neutral face and the six basic expressions in data/expressions.json's order, with their AUs.
function basicExpressions(dataDir) {
  const file = path.join(dataDir, 'expressions.json');
  const defined = readJson(file).expressions || {};
  for (const name of Object.keys(expectedLabel)) {
    if (!(name in defined)) fail(`${file} has no expression '${name}'; make fidelity measures all seven`);
  }
  return Object.keys(defined)
    .filter((name) => name in expectedLabel)
    .map((name) => ({ name, aus: defined[name] }));
}

/// Every single AU the library calibrates (combination keys such as "1+2" left out), in code order.
function calibratedAus(dataDir) {
  const library = readJson(path.join(dataDir, 'au_library.json'));
  const catalogue = readJson(path.join(dataDir, 'facs', 'au_catalogue.json'));
  return Object.keys(library.units || {})
    .filter((key) => /^[0-9]+$/.test(key))
    .sort((a, b) => Number(a) - Number(b))
    .map((code) => ({ code, name: catalogue.units?.[code]?.name ?? '' }));
}

/// The calibrated AUs that only turn the head (every channel of kind "head" with a yaw, pitch or
/// roll motion in data/face/rig.json), each with the view of the neutral head that shows the same
/// pose: the camera turned the other way for yaw and pitch, the image rolled for roll.
function headPoses(dataDir) {
  const rig = readJson(path.join(dataDir, 'face', 'rig.json'));
  const library = readJson(path.join(dataDir, 'au_library.json'));
  const turns = new Map(
    (rig.channels || [])
      .filter((c) => c.kind === 'head' && ['yaw', 'pitch', 'roll'].includes(c.motion))
      .map((c) => [c.name, c]),
  );
  const poses = [];
  for (const au of calibratedAus(dataDir)) {
    const muscles = Object.entries(library.units[au.code].muscles || {});
    if (muscles.length === 0 || !muscles.every(([name]) => turns.has(name))) continue;
    const pose = { ...au, yaw: 0, pitch: 0, roll: 0 };
    for (const [name, activation] of muscles) pose[turns.get(name).motion] += turns.get(name).amount * activation;
    poses.push({ ...pose, cameraYaw: -pose.yaw, cameraPitch: -pose.pitch });
  }
  return poses;
}

// The same stem render --batch gives a stimulus (app/cmd_render.cpp fileStem).
function batchImageName(label, index) {
  return `${String(index + 1).padStart(2, '0')}_${label.replace(/[^A-Za-z0-9]/g, '_').slice(0, 48)}.png`;
}

function writeStimuli(options) {
  const dataDir = need(options, 'data-dir');
  const outDir = need(options, 'out-dir');
  fs.mkdirSync(outDir, { recursive: true });
  const header = '# Written by tools/fidelity/report.mjs for make fidelity.\n';
  const expressions = basicExpressions(dataDir).map((e) => `${e.name} = ${e.name}`);
  fs.writeFileSync(path.join(outDir, 'expressions.txt'), header + expressions.join('\n') + '\n');
  const calibrated = calibratedAus(dataDir);
  if (calibrated.length === 0) fail(`${path.join(dataDir, 'au_library.json')} calibrates no single AU`);
  const aus = calibrated.map((au) => `AU${au.code} = ${au.code}`);
  fs.writeFileSync(path.join(outDir, 'single_aus.txt'), header + aus.join('\n') + '\n');
  // The same AUs at the intensities below E, for how the detector's score follows an AU's size.
  const series = calibrated.flatMap((au) => lowerIntensities.map((i) => `AU${au.code}${i} = ${au.code}${i}`));
  fs.writeFileSync(path.join(outDir, 'single_au_series.txt'), header + series.join('\n') + '\n');
  // CODE CAMERA_YAW CAMERA_PITCH ROLL for run.sh: the neutral head seen as each head AU at E
  // shows it, and the rolls the photograph baseline is read at.
  const poses = headPoses(dataDir).map((p) => `${p.code} ${p.cameraYaw} ${p.cameraPitch} ${p.roll}`);
  fs.writeFileSync(path.join(outDir, 'head_poses.txt'), poses.join('\n') + (poses.length ? '\n' : ''));
}

/// The classifier's lines keyed by image path relative to `rendersDir`.
function readClassified(file, rendersDir) {
  const results = new Map();
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    if (!line.trim()) continue;
    const result = JSON.parse(line);
    results.set(path.relative(rendersDir, path.resolve(result.file)), result);
  }
  return results;
}

function lookup(results, view, label, index) {
  const key = path.join(view, batchImageName(label, index));
  const result = results.get(key);
  if (!result) fail(`no classification for ${key}; did render --batch name its images differently?`);
  return result;
}

const fixed = (x, digits = 2) => x.toFixed(digits);
const median = (values) => {
  const sorted = [...values].sort((a, b) => a - b);
  const middle = Math.floor(sorted.length / 2);
  return sorted.length % 2 ? sorted[middle] : (sorted[middle - 1] + sorted[middle]) / 2;
};

function reading(result) {
  return result.detected ? `${result.top} ${fixed(result.top_prob)}` : 'no face';
}

function writeSheetLabels(options) {
  const outDir = need(options, 'out-dir');
  const renders = need(options, 'renders');
  const results = readClassified(need(options, 'classified'), renders);
  const expressions = basicExpressions(need(options, 'data-dir'));
  for (const view of views) {
    const lines = expressions.map((e, i) => `${e.name}: ${reading(lookup(results, view, e.name, i))} = ${e.name}`);
    fs.writeFileSync(path.join(outDir, `sheet_${view}.txt`), lines.join('\n') + '\n');
  }
}

function stackSheets(options) {
  const output = need(options, 'output');
  if (options.files.length === 0) fail('stack: no images given');
  const require = requireFrom(options.modules || defaultModulesDir, 'pngjs', tool);
  const { PNG } = require('pngjs');
  const sheets = options.files.map((file) => PNG.sync.read(fs.readFileSync(file)));
  const width = Math.max(...sheets.map((s) => s.width));
  const height = sheets.reduce((sum, s) => sum + s.height, 0);
  const out = new PNG({ width, height });
  // The sheets' own background colour (their top-left pixel) fills any width they lack.
  for (let i = 0; i < width * height; ++i) sheets[0].data.copy(out.data, i * 4, 0, 4);
  let top = 0;
  for (const sheet of sheets) {
    for (let y = 0; y < sheet.height; ++y) {
      sheet.data.copy(out.data, ((top + y) * width) * 4, y * sheet.width * 4, (y + 1) * sheet.width * 4);
    }
    top += sheet.height;
  }
  fs.writeFileSync(output, PNG.sync.write(out));
}

function verdict(result, expected) {
  if (!result.detected) return 'FAIL (no face)';
  const reasons = [];
  if (result.top !== expected) reasons.push(`reads ${result.top}`);
  if (result.score < detectorGoal) reasons.push(`detector < ${detectorGoal}`);
  return reasons.length === 0 ? 'PASS' : `FAIL (${reasons.join(', ')})`;
}

// The view's own render and those moved by each [yaw, pitch] offset (renders/VIEW@YAW,PITCH): how
// many read as the expression, and the range of the detector's score over them.
function nearbyViews(results, view, e, i, offsets) {
  const all = [
    lookup(results, view, e.name, i),
    ...offsets.map(([yaw, pitch]) => lookup(results, `${view}@${yaw},${pitch}`, e.name, i)),
  ];
  const expected = expectedLabel[e.name];
  const reads = all.filter((r) => r.detected && r.top === expected).length;
  const scores = all.map((r) => r.score);
  return { reads, count: all.length, low: Math.min(...scores), high: Math.max(...scores) };
}

function expressionTable(results, expressions, view, offsets) {
  const mirrorColumn = expressions.some((e, i) => lookup(results, view, e.name, i).mirror_score !== undefined);
  const nearbyColumn = offsets.length > 0;
  const rows = [
    `| expression | AUs | expected | reads as | p(expected) | detector |${mirrorColumn ? ' mirrored |' : ''}` +
      `${nearbyColumn ? ' nearby views |' : ''} result |`,
    `|---|---|---|---|---|---|${mirrorColumn ? '---|' : ''}${nearbyColumn ? '---|' : ''}---|`,
  ];
  const outcome = {
    readsAsItself: 0,
    neutralReadsNeutral: false,
    scores: [],
    nearbyReads: 0,
    nearbyCount: 0,
    holding: [], // expressions that read as themselves in more than half of the nearby views
  };
  expressions.forEach((e, i) => {
    const result = lookup(results, view, e.name, i);
    const expected = expectedLabel[e.name];
    const pExpected = result.detected ? fixed(result.expressions[expected] ?? 0) : '-';
    let nearby = '';
    if (nearbyColumn) {
      const n = nearbyViews(results, view, e, i, offsets);
      nearby = ` ${n.reads}/${n.count} (${fixed(n.low)}-${fixed(n.high)}) |`;
      if (e.name !== 'neutral') {
        outcome.nearbyReads += n.reads;
        outcome.nearbyCount += n.count;
        if (2 * n.reads > n.count) outcome.holding.push(e.name);
      }
    }
    rows.push(
      `| ${e.name} | ${e.aus || '-'} | ${expected} | ${reading(result)} | ${pExpected} | ` +
        `${fixed(result.score)} |${mirrorColumn ? ` ${result.mirror_score === undefined ? '-' : fixed(result.mirror_score)} |` : ''}` +
        `${nearby} ${verdict(result, expected)} |`,
    );
    const readsAsItself = result.detected && result.top === expected;
    if (e.name === 'neutral') outcome.neutralReadsNeutral = readsAsItself;
    else if (readsAsItself) outcome.readsAsItself += 1;
    outcome.scores.push({ score: result.score, image: `${e.name}, ${view}` });
  });
  return { table: rows.join('\n'), outcome };
}

/// What the detector gives a head turned as far as each head AU at E turns ours: the AU's render,
/// the neutral head seen from the same angle (renders/poses/CODE.png for yaw and pitch; the
/// baseline's rolled neutral for roll) and photographs of people rolled as far (the baseline).
function headPoseSection(results, dataDir, auRows, baselineFile) {
  const poses = headPoses(dataDir);
  if (poses.length === 0) return '';
  const baseline = baselineFile ? readJson(baselineFile) : null;
  const atRoll = (roll) => {
    const k = baseline ? baseline.angles.indexOf(roll) : -1;
    if (k < 0) return null;
    const scores = baseline.photos.map((p) => p.scores[k]);
    return { neutral: baseline.neutral.scores[k], median: median(scores), good: scores.filter((x) => x >= detectorGoal).length, count: scores.length };
  };
  const describe = (p) =>
    [p.yaw && `${Math.abs(p.yaw)} degrees of yaw`, p.pitch && `${Math.abs(p.pitch)} degrees of pitch`, p.roll && `${Math.abs(p.roll)} degrees of roll`]
      .filter(Boolean)
      .join(', ');
  const gaps = [];
  const rows = poses.map((p) => {
    const au = auRows.find(({ au: a }) => a.code === p.code);
    let neutral = '-';
    const gap = (score) => au && gaps.push(score - au.result.score);
    let photos = '- (a photograph cannot be turned)';
    if (p.roll && !p.yaw && !p.pitch) {
      const r = atRoll(p.roll);
      if (r) {
        neutral = `${fixed(r.neutral)} (the front render rolled ${p.roll})`;
        gap(r.neutral);
        photos = `median ${fixed(r.median)}; ${r.good} of ${r.count} at ${detectorGoal} or more`;
      }
    } else if (!p.roll) {
      const key = path.join('poses', `${p.code}.png`);
      const result = results.get(key);
      if (result) {
        neutral = `${fixed(result.score)} (--yaw ${p.cameraYaw} --pitch ${p.cameraPitch})`;
        gap(result.score);
      }
    }
    return `| ${p.code} | ${p.name} | ${describe(p)} | ${au ? fixed(au.result.score) : '-'} | ${neutral} | ${photos} |`;
  });
  const upright = atRoll(0);
  const uprightNote = upright
    ? `Upright, the same photographs score a median of ${fixed(upright.median)}, ${upright.good} of ${upright.count} ` +
      `at ${detectorGoal} or more, and the neutral render ${fixed(upright.neutral)}.`
    : 'The photograph baseline was not measured (no --baseline).';
  const below = gaps.filter((g) => g > 0);
  const gapNote =
    gaps.length === 0
      ? ''
      : below.length === 0
        ? 'Each head AU at E scores at least as well as the still head seen from the same angle.'
        : `${below.length} of ${gaps.length} head AUs at E score below the still head seen from the same ` +
          `angle, by ${fixed(Math.min(...below))} to ${fixed(Math.max(...below))}: that part is not the angle's. ` +
          `The two differ in the light (it keeps its place beside the camera, so a turning face turns ` +
          `under it) and in the neck, which twists.`;
  return `
## A turned head: what the detector allows

The head AUs at E turn the head ${[...new Set(poses.map((p) => Math.abs(p.yaw || p.pitch || p.roll)))].join(', ')} degrees,
as far as people turn deliberately. The face detector was trained on photographs, most of them upright and
near frontal, so a turned face scores lower whoever it belongs to. Beside each AU: the neutral head
seen from the angle the AU turns it to, and faces in photographs of people (face-api.js's demo
pictures, ${baseline ? baseline.photos.length : 0} faces, \`tools/fidelity/photo_baseline.mjs\`) cut to the renders' framing,
turned upright and rolled as far. ${uprightNote} ${gapNote}

| AU | name | pose at E | AU at E | neutral, same view | photographs, same roll |
|---|---|---|---|---|---|
${rows.join('\n')}
`;
}

function writeMarkdown(options) {
  const output = need(options, 'output');
  const dataDir = need(options, 'data-dir');
  const renders = need(options, 'renders');
  const meta = readJson(need(options, 'meta'));
  const results = readClassified(need(options, 'classified'), renders);
  const expressions = basicExpressions(dataDir);
  const aus = calibratedAus(dataDir);

  const offsets = meta.nearby_offsets ?? [];
  const front = expressionTable(results, expressions, 'front', offsets);
  const threeQuarter = expressionTable(results, expressions, 'three-quarter', offsets);
  const expressionScores = [...front.outcome.scores, ...threeQuarter.outcome.scores];
  const auRows = aus.map((au, i) => {
    const result = lookup(results, 'aus', `AU${au.code}`, i);
    const series = lowerIntensities.map((intensity, j) =>
      lookup(results, 'au_series', `AU${au.code}${intensity}`, i * lowerIntensities.length + j),
    );
    return { au, result, series };
  });
  const lowest = (scores) => scores.reduce((a, b) => (b.score < a.score ? b : a));
  const lowestExpression = lowest(expressionScores);
  const lowestAu = lowest(auRows.map(({ au, result }) => ({ score: result.score, image: au.code })));
  const basicCount = expressions.length - 1;
  const auShortfalls = auRows.filter(({ result }) => result.score < detectorGoal);
  const goalMet =
    front.outcome.readsAsItself === basicCount &&
    front.outcome.neutralReadsNeutral &&
    threeQuarter.outcome.readsAsItself >= basicCount - 1 &&
    lowestExpression.score >= detectorGoal &&
    lowestAu.score >= detectorGoal;
  const summary =
    `Front: ${front.outcome.readsAsItself}/${basicCount} read as themselves (goal ${basicCount}/${basicCount}), ` +
    `neutral ${front.outcome.neutralReadsNeutral ? 'reads' : 'does not read'} as neutral. ` +
    `Three-quarter: ${threeQuarter.outcome.readsAsItself}/${basicCount} (goal ${basicCount - 1}/${basicCount}). ` +
    `Lowest detector score (goal ${detectorGoal}): ${fixed(lowestExpression.score)} over the expressions ` +
    `(${lowestExpression.image}), ${fixed(lowestAu.score)} over the single AUs (AU ${lowestAu.image}). ` +
    (auShortfalls.length
      ? `Single AUs under ${detectorGoal}: ${auShortfalls.map(({ au, result }) => `AU ${au.code} (${fixed(result.score)})`).join(', ')}. `
      : '') +
    `Goal ${goalMet ? 'met' : 'not met'}.`;
  // How far the detector's score moves when the same render is flipped left-right (the same face
  // and light, the sides exchanged): a gap that size is the detector's, not the face's.
  const mirrored = [
    ...expressions.flatMap((e, i) =>
      ['front', 'three-quarter'].map((view) => ({ result: lookup(results, view, e.name, i), image: `${e.name}, ${view}` })),
    ),
    ...auRows.map(({ au, result }) => ({ result, image: `AU ${au.code}` })),
  ].filter(({ result }) => result.mirror_score !== undefined);
  const widest = mirrored.reduce(
    (a, b) => (Math.abs(b.result.score - b.result.mirror_score) > Math.abs(a.result.score - a.result.mirror_score) ? b : a),
    mirrored[0],
  );
  const mirrorNote = widest
    ? `**How far the detector's score moves by itself:** every render was also read flipped ` +
      `left-right (the same face and light, left and right exchanged). The widest gap ` +
      `between the two scores is ${fixed(Math.abs(widest.result.score - widest.result.mirror_score))} ` +
      `(${widest.image}: ${fixed(widest.result.score)}, mirrored ${fixed(widest.result.mirror_score)}); ` +
      `the median gap is ${fixed(median(mirrored.map(({ result }) => Math.abs(result.score - result.mirror_score))))}. ` +
      `${mirrored.filter(({ result }) => Math.abs(result.score - result.mirror_score) > 0.1).length} of ${mirrored.length} ` +
      `renders move by more than 0.1.`
    : '';
  const mirrorColumn = mirrored.length > 0;
  const signed = (o) => (o > 0 ? `+${o}` : `${o}`);
  const yaws = [...new Set(offsets.map(([yaw]) => yaw))].sort((a, b) => a - b);
  const pitches = [...new Set(offsets.map(([, pitch]) => pitch))].sort((a, b) => a - b);
  const missing = (view) =>
    expressions.filter((e) => e.name !== 'neutral' && !view.outcome.holding.includes(e.name)).map((e) => e.name);
  const holdingNote = (view) =>
    `${view.outcome.holding.length} of ${basicCount}` + (missing(view).length ? ` (not ${missing(view).join(', ')})` : '');
  const nearbyNote =
    offsets.length > 0
      ? `**How far a reading holds:** each expression was also rendered with the camera moved round its ` +
        `view, turned ${yaws.map(signed).join(', ')} degrees in yaw and ${pitches.map(signed).join(", ")} in pitch ` +
        `(every pair but the view's own), a change in where a viewer stands that no one would call another ` +
        `expression. "nearby views" counts the ${offsets.length + 1} views (the view's own and the moved ones) that ` +
        `read as the expression, with the range of the detector's score over them. Over the six expressions: front ` +
        `${front.outcome.nearbyReads} of ${front.outcome.nearbyCount} read as themselves, three-quarter ` +
        `${threeQuarter.outcome.nearbyReads} of ${threeQuarter.outcome.nearbyCount}. Read as themselves in more ` +
        `than half of the nearby views: front ${holdingNote(front)}, three-quarter ${holdingNote(threeQuarter)}; a ` +
        `reading held by fewer is a coin toss that the view's own render won or lost. The goal is judged on the ` +
        `views' own renders only, as issue #11 states it.`
      : '';

  const poseSection = headPoseSection(results, dataDir, auRows, options.baseline);

  const text = `# Expression fidelity: what a model of real faces reads in the face

Issue #11's measurement. Each basic expression and the neutral face are rendered at
${meta.size} in the front and three-quarter views and read by face-api.js
(\`@vladmandic/face-api\` ${meta.face_api}, MIT; an SSD face detector, 68 landmarks and a 7-way
expression net trained on photographs of people, never on this face). Every calibrated AU is
rendered alone at E, and at A to D (front view). "reads as" is the classifier's top label and its probability;
"detector" is the face detector's score (photographs of people score above 0.9; detection
threshold ${meta.min_confidence}, so a face it doubts is still read); "mirrored" is its score of the
same render flipped left-right, which a detector indifferent to sides would score alike (shown,
not judged). Regenerate with the command below.

- Date: ${meta.date}
- Commit: \`${meta.commit}\`${meta.dirty ? ' with uncommitted changes' : ''}
- Command: \`${meta.command}\`${meta.other_binary ? ' (with FACSIMILE_BIN naming a binary built elsewhere)' : ''}${meta.render_args ? `\n- Render switches: \`${meta.render_args}\` (on every render; the default face is drawn without them)` : ''}
- Time: ${meta.seconds} s (renders and classification, npm install excluded)

**Goal** (issue #11): in the front view all six read as themselves and neutral as neutral; at
least 5 of 6 in the three-quarter view; the detector's score at least ${detectorGoal} on every one
(here every render, the single AUs included). A row passes when it reads as itself and its
detector score reaches ${detectorGoal}.

**Summary:** ${summary}

${mirrorNote}

${nearbyNote}

## Front view

${front.table}

## Three-quarter view

${threeQuarter.table}

![The neutral face and the basic expressions, front (top) and three-quarter (bottom), each labelled with what face-api.js reads](images/fidelity_contact_sheet.png)

## Single AUs at E (front view)

"detector" and "reads as" are the AU at E. "detector at ${lowerIntensities.join(', ')}" is the detector's
score of the same AU rendered at each lower intensity (front view too): how the score follows the
size of the movement. For an AU that falls short at E it tells a face that looks wrong (low at every
intensity) from a movement the detector scores lower the further it goes (high at A, falling
towards E).

| AU | name | detector |${mirrorColumn ? ' mirrored |' : ''} reads as | detector at ${lowerIntensities.join(', ')} |
|---|---|---|${mirrorColumn ? '---|' : ''}---|---|
${auRows
  .map(({ au, result, series }) => {
    const mirror = mirrorColumn ? ` ${result.mirror_score === undefined ? '-' : fixed(result.mirror_score)} |` : '';
    return `| ${au.code} | ${au.name} | ${fixed(result.score)} |${mirror} ${reading(result)} | ${series.map((r) => fixed(r.score)).join(', ')} |`;
  })
  .join('\n')}
${poseSection}`;
  fs.writeFileSync(output, text);
  console.log(summary);
}

const [step, ...rest] = process.argv.slice(2);
const options = parseArgs(rest);
const steps = { stimuli: writeStimuli, labels: writeSheetLabels, stack: stackSheets, markdown: writeMarkdown };
if (!steps[step]) fail(`the first argument is a step: ${Object.keys(steps).join(', ')} (got '${step ?? ''}')`);
steps[step](options);
