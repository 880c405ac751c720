// `npm run eval:detector [-- --frames N --seed S --sets clean,cluttered,empty,photo --photo-pool tone,inkSpread,… --photo-max 1..6 --out DIR --dump-falses DIR --dump-misses DIR --features FILE.jsonl --wasm FILE]`: recall, precision and accuracy of detect + locate on a freshly
// rendered, randomised data set (clean, cluttered-degraded and marker-free frames, and photographs: @roundel/scene's photoScene
// with one to three camera / print conditions or combined degradations per frame), printed as a table against the targets;
// the photo set adds tables by condition and by marker radius. Each miss is listed (stderr) with the test that ended the dark
// segment nearest to it (the rejection code, or "no segment"). --wasm runs another build of the detector module (e.g. the
// previous commit's, for a before/after table on the same frames).
import { appendFileSync, mkdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import { createDetector, detectorWasmUrl } from '@roundel/detector';
import {
  ALL_CONDITIONS,
  createRng,
  facingCamera,
  makeCamera,
  photoScene,
  renderScene,
  writePNG,
  writeTruthJSON,
  type CameraModel,
  type PhotoCondition,
  type RenderOptions,
  type Rng,
  type ScenePlanar,
  type TruthMarker,
  type Vec3,
} from '@roundel/scene';
import { locateTargets, type Located } from './locate.ts';
import { markdownTable } from './table.ts';

const OUTER = 0.122,
  INNER = 0.05;
const argv = process.argv.slice(2);
const opt = (name: string, dflt: string) => {
  const i = argv.indexOf(name);
  return i >= 0 && i + 1 < argv.length ? argv[i + 1] : dflt;
};
const FRAMES = Number(opt('--frames', '60'));
const OUT = argv.includes('--out') ? opt('--out', '') : '';
const SEED = Number(opt('--seed', '2026'));
const DUMP = argv.includes('--dump-falses') ? opt('--dump-falses', '') : '';
const DUMP_MISSES = argv.includes('--dump-misses') ? opt('--dump-misses', '') : '';
const SETS = opt('--sets', 'clean,cluttered,empty').split(',');
const KINDS = ['clean', 'cluttered', 'empty', 'photo'];
// photo set: conditions to draw from (default all) and most at once (default 3); --photo-max 1 isolates each condition
const PHOTO_POOL = argv.includes('--photo-pool') ? (opt('--photo-pool', '').split(',') as PhotoCondition[]) : undefined;
const PHOTO_MAX = Number(opt('--photo-max', '3'));
for (const c of PHOTO_POOL ?? [])
  if (!ALL_CONDITIONS.includes(c)) throw new Error(`--photo-pool: unknown condition "${c}" (choose from ${ALL_CONDITIONS.join(', ')})`);
const FEATURES = argv.includes('--features') ? opt('--features', '') : '';
const WASM = argv.includes('--wasm') ? opt('--wasm', '') : '';
for (const s of SETS) if (!KINDS.includes(s)) throw new Error(`--sets: unknown set "${s}" (choose from ${KINDS.join(', ')})`);
let missedInFrame = false;

function randomCamera(rng: Rng): CameraModel {
  const res = [
    [640, 480],
    [1280, 720],
    [1920, 1080],
  ][Math.floor(rng() * 3)];
  return makeCamera(res[0], res[1], {
    hfovDeg: 55 + rng() * 20,
    cx: (res[0] - 1) / 2 + (rng() - 0.5) * 20,
    cy: (res[1] - 1) / 2 + (rng() - 0.5) * 20,
    k1: -0.2 + rng() * 0.25,
    k2: rng() * 0.1,
    p1: (rng() - 0.5) * 0.002,
    p2: (rng() - 0.5) * 0.002,
  });
}

const at = (cam: CameraModel, u: number, v: number, z: number): Vec3 => [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];

/** Places `n` markers (0.5–4 m, tilt ≤ 60°) whose projected discs do not overlap and stay inside the frame. */
function placeMarkers(cam: CameraModel, rng: Rng, n: number): ScenePlanar[] {
  const placed: { u: number; v: number; r: number }[] = [];
  const objects: ScenePlanar[] = [];
  for (let tries = 0; objects.length < n && tries < 400; tries++) {
    const z = 0.5 + rng() * 3.5;
    const r = (((OUTER / 2) * cam.fx) / z) * 1.35;
    if (2 * r > cam.height * 0.9) continue;
    const u = r + rng() * (cam.width - 2 * r),
      v = r + rng() * (cam.height - 2 * r);
    if (placed.some((p) => Math.hypot(p.u - u, p.v - v) < p.r + r)) continue;
    placed.push({ u, v, r });
    const p = at(cam, u, v, z);
    objects.push({ kind: 'roundel', position: p, R: facingCamera(p, rng() * 60 * (Math.PI / 180), rng() * Math.PI, rng() * Math.PI) });
  }
  return objects;
}

function distractors(cam: CameraModel, rng: Rng, n: number): ScenePlanar[] {
  const out: ScenePlanar[] = [];
  for (let i = 0; i < n; i++) {
    const z = 0.6 + rng() * 3;
    const p = at(cam, rng() * cam.width, rng() * cam.height, z);
    const R = facingCamera(p, rng() * 0.9, rng() * Math.PI, rng() * Math.PI);
    const k = Math.floor(rng() * 6);
    if (k === 0)
      out.push({ kind: 'ring', position: p, R, outerDiameterM: OUTER, innerDiameterM: OUTER * (rng() < 0.5 ? 0.3 : 0.6), paperM: 0.16 });
    else if (k === 1) out.push({ kind: 'disc', position: p, R, outerDiameterM: 0.04 + rng() * 0.1, paperM: 0 });
    else if (k === 2)
      out.push({
        kind: 'holedSquare',
        position: p,
        R,
        sideM: 0.1,
        holeShape: rng() < 0.5 ? 'round' : 'square',
        holeSizeM: 0.04,
        paperM: 0.14,
      });
    else if (k === 3) out.push({ kind: 'strokes', position: p, R, text: 'OCDeo80', letterHeightM: 0.03 + rng() * 0.05, paperM: 0 });
    else if (k === 4) {
      // a bare ring of any size and any ratio except the marker's own (0.41 ± 20 %: that ring would be a marker)
      const outer = 0.05 + rng() * 0.1,
        ratio = rng() < 0.5 ? 0.15 + rng() * 0.18 : 0.5 + rng() * 0.25;
      out.push({ kind: 'ring', position: p, R, outerDiameterM: outer, innerDiameterM: outer * ratio, paperM: 0 });
    } else out.push({ kind: 'checker', position: p, R, widthM: 0.12, heightM: 0.12, squareM: 0.02 });
  }
  return out;
}

function degradation(rng: Rng): Partial<RenderOptions> {
  const d: Partial<RenderOptions> = { noiseSigma: 1 + rng() * 3 };
  const pick = Math.floor(rng() * 7);
  if (pick === 0) d.gradient = { fromGain: 0.25 + rng() * 0.3, toGain: 1.0 + rng() * 0.2, angleRad: rng() * 6.28 };
  if (pick === 1) d.blurSigmaPx = 0.8 + rng() * 1.2;
  if (pick === 2) d.jpegQuality = 35 + Math.floor(rng() * 40);
  if (pick === 3) d.contrast = 0.3 + rng() * 0.3;
  if (pick === 4) d.gain = 0.2 + rng() * 0.2;
  if (pick === 5) d.motionBlur = { dxPx: (rng() - 0.5) * 10, dyPx: (rng() - 0.5) * 10 };
  if (pick === 6) Object.assign(d, { radialLight: { centreGain: 1.2, edgeGain: 0.3 + rng() * 0.2 }, vignette: 0.4 });
  if (rng() < 0.3) d.jpegQuality = 60 + Math.floor(rng() * 30);
  return d;
}

interface Tally {
  frames: number;
  visible: number;
  found: number;
  detections: number;
  falses: number;
  centreErr: number[];
  relErr: number[];
}
const tally = (): Tally => ({ frames: 0, visible: 0, found: 0, detections: 0, falses: 0, centreErr: [], relErr: [] });

function score(
  t: Tally,
  truth: TruthMarker[],
  located: Located[],
  where: string,
  quiet = false,
  hits?: { radiusPx: number; hit: boolean }[],
  why?: (tr: TruthMarker) => string,
): Located[] {
  t.frames++;
  t.detections += located.length;
  const used = new Set<number>();
  for (const tr of truth) {
    let best = -1,
      bestD = Infinity;
    located.forEach((l, i) => {
      const d = Math.hypot(l.u - tr.centrePx[0], l.v - tr.centrePx[1]);
      if (!used.has(i) && d < bestD) ((bestD = d), (best = i));
    });
    const hit = best >= 0 && bestD < Math.max(2, 0.3 * tr.outerRadiusPx);
    if (hit) used.add(best);
    if (!tr.visible) continue;
    t.visible++;
    hits?.push({ radiusPx: tr.outerRadiusPx, hit });
    if (!hit && quiet) continue;
    if (!hit) {
      missedInFrame = true;
      const tiltDeg = (Math.acos(Math.min(1, Math.abs(tr.normal[2]))) * 180) / Math.PI;
      process.stderr.write(
        `missed: ${where} at (${tr.centrePx[0].toFixed(1)}, ${tr.centrePx[1].toFixed(1)}) radius ${tr.outerRadiusPx.toFixed(1)} px, ${tr.distanceM.toFixed(2)} m, tilt ${tiltDeg.toFixed(0)}° to the optical axis${why ? `: ${why(tr)}` : ''}\n`,
      );
      continue;
    }
    t.found++;
    const l = located[best];
    t.centreErr.push(bestD);
    t.relErr.push(
      Math.hypot(l.position[0] - tr.position[0], l.position[1] - tr.position[1], l.position[2] - tr.position[2]) / tr.distanceM,
    );
  }
  t.falses += located.length - used.size;
  return located.filter((_, i) => !used.has(i));
}

const q = (xs: number[], p: number) => {
  if (!xs.length) return NaN;
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.min(s.length - 1, Math.floor(p * s.length))];
};

async function main() {
  const det = await createDetector(readFileSync(WASM || detectorWasmUrl), { outerDiameterM: OUTER, innerDiameterM: INNER, track: false });
  const rng = createRng(SEED);
  const sets = { clean: tally(), cluttered: tally(), empty: tally(), photo: tally() };
  const byCondition = new Map<string, Tally>();
  const radiusHits: { radiusPx: number; hit: boolean }[] = [];
  if (OUT) for (const s of Object.keys(sets)) mkdirSync(join(OUT, s), { recursive: true });
  for (let i = 0; i < FRAMES; i++) {
    for (const kind of Object.keys(sets) as (keyof typeof sets)[]) {
      if (!SETS.includes(kind)) continue;
      let cam: CameraModel,
        frame: { width: number; height: number; luma: Uint8Array; truth: TruthMarker[] },
        conditions: string[] = [];
      if (kind === 'photo') {
        // Its own seeds: the photo set leaves the other sets' frames as they were.
        const ps = photoScene(SEED * 1009 + i, { pool: PHOTO_POOL, maxConditions: PHOTO_MAX });
        ((cam = ps.camera), (frame = ps.frame), (conditions = ps.conditions));
      } else {
        cam = randomCamera(rng);
        const markers = kind === 'empty' ? [] : placeMarkers(cam, rng, 1 + Math.floor(rng() * 4));
        const clutter = kind === 'clean' ? [] : distractors(cam, rng, 4 + Math.floor(rng() * 8));
        // Distractors first so markers (listed later) are drawn on top only where nearer; truth marks occluded ones.
        frame = renderScene({
          camera: cam,
          objects: [...clutter, ...markers],
          floorTexture: kind !== 'clean',
          supersample: 3,
          seed: SEED + i * 3 + kind.length,
          ...(kind === 'clean' ? { noiseSigma: 1 } : degradation(rng)),
        });
      }
      det.reset();
      const located = locateTargets(cam, det.detect(frame.luma, frame.width, frame.height).targets, OUTER, INNER);
      missedInFrame = false;
      const where = `${kind} frame ${i} (${frame.width}x${frame.height}${conditions.length ? ` ${conditions.join('+')}` : ''})`;
      // (each miss with the test that ended the dark segment nearest to it: Detector.explain, a cold scan of the frame)
      const why = (tr: TruthMarker): string => {
        const e = det.explain(frame.luma, frame.width, frame.height, [{ u: tr.centrePx[0], v: tr.centrePx[1], rPx: tr.outerRadiusPx }])[0];
        return e.code === null ? 'no segment' : `${e.code} ${e.reason}`;
      };
      const falses = score(sets[kind], frame.truth, located, where, false, kind === 'photo' ? radiusHits : undefined, why);
      for (const c of conditions) {
        if (!byCondition.has(c)) byCondition.set(c, tally());
        score(byCondition.get(c)!, frame.truth, located, where, true);
      }
      if (DUMP_MISSES && missedInFrame) {
        mkdirSync(DUMP_MISSES, { recursive: true });
        writePNG(join(DUMP_MISSES, `${kind}-${i}.png`), frame);
        writeTruthJSON(join(DUMP_MISSES, `${kind}-${i}.json`), { camera: cam, truth: frame.truth });
      }
      if (FEATURES)
        for (const l of located) {
          const t = l.target;
          appendFileSync(
            FEATURES,
            `${JSON.stringify({
              kind,
              frame: i,
              false: falses.includes(l),
              a: t.outer.a,
              b: t.outer.b,
              ia: t.inner.a,
              ib: t.inner.b,
              ring: t.ringBrightness,
              disc: t.discBrightness,
              thr: t.threshold,
              blur: t.blurSigmaPx,
              score: t.score,
              nR: t.outerPixels,
              nD: t.innerPixels,
            })}\n`,
          );
        }
      for (const f of falses) {
        const e = f.target.outer;
        process.stderr.write(
          `false detection: ${kind} frame ${i} (${frame.width}x${frame.height}) at (${e.cx.toFixed(1)}, ${e.cy.toFixed(1)}) a=${e.a.toFixed(1)} b=${e.b.toFixed(1)} score=${f.target.score.toFixed(3)}\n`,
        );
        if (DUMP) {
          mkdirSync(DUMP, { recursive: true });
          writePNG(join(DUMP, `${kind}-${i}.png`), frame);
        }
      }
      if (OUT) {
        const name = `${String(i).padStart(4, '0')}`;
        writePNG(join(OUT, kind, `${name}.png`), frame);
        writeTruthJSON(join(OUT, kind, `${name}.json`), { camera: cam, truth: frame.truth });
      }
    }
    if (i % 10 === 9) process.stderr.write(`${i + 1}/${FRAMES}\n`);
  }
  const rows = [
    ['set', 'frames', 'recall', 'precision', 'false/frame', 'centre med px', 'centre p95 px', '3D med %', '3D p95 %', 'target'],
  ];
  const fmt = (v: number, d = 3) => (Number.isFinite(v) ? v.toFixed(d) : '-');
  const targets = {
    clean: 'recall ≥ 99.5 %, 3D med ≤ 0.10 %',
    cluttered: 'recall ≥ 95 %, precision ≥ 99 %',
    empty: '≤ 0.02 false/frame',
    photo: 'recall ≥ 95 %, precision ≥ 99 %',
  };
  const row = (name: string, t: Tally, target: string): string[] => [
    name,
    String(t.frames),
    t.visible ? `${((100 * t.found) / t.visible).toFixed(2)} % (${t.found}/${t.visible})` : '-',
    t.detections ? `${((100 * (t.detections - t.falses)) / t.detections).toFixed(2)} %` : '-',
    fmt(t.falses / t.frames, 3),
    fmt(q(t.centreErr, 0.5)),
    fmt(q(t.centreErr, 0.95)),
    fmt(q(t.relErr, 0.5) * 100),
    fmt(q(t.relErr, 0.95) * 100),
    target,
  ];
  for (const [name, t] of Object.entries(sets)) if (SETS.includes(name)) rows.push(row(name, t, targets[name as keyof typeof targets]));
  console.log(markdownTable(rows));
  if (SETS.includes('photo')) {
    console.log('\nphoto set by condition (a frame counts under each of its one to three conditions):\n');
    const crow = [
      ['condition', 'frames', 'recall', 'precision', 'false/frame', 'centre med px', 'centre p95 px', '3D med %', '3D p95 %', 'target'],
    ];
    const order = [...ALL_CONDITIONS].filter((c) => byCondition.has(c));
    for (const c of order) crow.push(row(c, byCondition.get(c)!, c === 'tiny' || c === 'huge' ? 'found' : 'recall ≥ 95 %'));
    console.log(markdownTable(crow));
    console.log('\nphoto set by marker outer radius:\n');
    const buckets: [number, number][] = [
      [0, 6],
      [6, 10],
      [10, 20],
      [20, 60],
      [60, 200],
      [200, 1e9],
    ];
    const brow = [['radius px', 'markers', 'recall']];
    for (const [lo, hi] of buckets) {
      const hs = radiusHits.filter((h) => h.radiusPx >= lo && h.radiusPx < hi);
      if (!hs.length) continue;
      const n = hs.filter((h) => h.hit).length;
      brow.push([hi > 1e8 ? `≥ ${lo}` : `${lo}–${hi}`, String(hs.length), `${((100 * n) / hs.length).toFixed(1)} % (${n}/${hs.length})`]);
    }
    console.log(markdownTable(brow));
  }
}

main().catch((e) => {
  console.error(e);
  process.exitCode = 1;
});
