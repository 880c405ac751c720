// Marker identities inside detect(): each target's code is read from the frame the detector just searched
// (decode.ts), and the pose helpers that use the code's geometry (pose-solution choice, yaw in the marker plane).
// Pure TypeScript: no DOM, no Node. Layout and method: README-ids.md.
import {
  codePoseResiduals,
  codeYawInPlane,
  completeDecodeOptions,
  decodeChecked,
  type CodeGeometry,
  type DecodeOptions,
  type DecodeReason,
  type PlanePose,
} from './decode.ts';
import { DEFAULT_CODE_BITS, MAX_CODE_BITS, makeIdSet, type IdSet } from './idcode.ts';

/** ID decoding options (`DetectorOptions.ids`); every field has a default, a patch may give any subset. */
export interface IdOptions {
  /** Read the ID code of every target in detect()/detectRGBA(). Default true; ~30–60 µs per coded target, ~3 µs per plain one. */
  enabled: boolean;
  /** Code bits n (the printed markers' set). Default 8. */
  bits: number;
  /** Minimum Hamming distance of the ID set (must match the printed sheet): 8 bits → 1: 30 IDs, 2: 16 IDs. Default 1. */
  minHamming: number;
  /** Targets whose outer radius √(a·b) is below this are reported unknown (reason 'small'), px. Default 20; lower reads smaller markers with more risk. */
  minRadiusPx: number;
  /** Reads below this confidence (0..1) are unknown (reason 'lowConfidence'). Default 0.5; higher = fewer, surer IDs. */
  minConfidence: number;
}

export const defaultIdOptions: Readonly<IdOptions> = Object.freeze({
  enabled: true,
  bits: DEFAULT_CODE_BITS,
  minHamming: 1,
  minRadiusPx: 20,
  minConfidence: 0.5,
});

const idRules: Record<Exclude<keyof IdOptions, 'enabled'>, { min: number; max: number; integer?: boolean }> = {
  bits: { min: 3, max: MAX_CODE_BITS, integer: true },
  minHamming: { min: 1, max: MAX_CODE_BITS, integer: true },
  minRadiusPx: { min: 0, max: 100000 },
  minConfidence: { min: 0, max: 1 },
};

/** Merges an `ids` patch into `base`, throwing an Error that names the option and its allowed range. */
export function mergeIdOptions(base: IdOptions, patch: unknown): IdOptions {
  if (patch === undefined) return { ...base };
  if (patch === null || typeof patch !== 'object' || Array.isArray(patch)) {
    throw new Error(
      `detector option ids must be an object { enabled?, bits?, minHamming?, minRadiusPx?, minConfidence? }, got ${JSON.stringify(patch)}`,
    );
  }
  const out: IdOptions = { ...base };
  for (const [key, value] of Object.entries(patch as Record<string, unknown>)) {
    if (value === undefined) continue;
    if (key === 'enabled') {
      if (typeof value !== 'boolean') throw new Error(`detector option ids.enabled must be a boolean, got ${String(value)}`);
      out.enabled = value;
      continue;
    }
    const rule = idRules[key as keyof typeof idRules];
    if (!rule) throw new Error(`unknown detector option "ids.${key}"; known: enabled, ${Object.keys(idRules).join(', ')}`);
    if (
      typeof value !== 'number' ||
      !Number.isFinite(value) ||
      value < rule.min ||
      value > rule.max ||
      (rule.integer && !Number.isInteger(value))
    ) {
      throw new Error(
        `detector option ids.${key} must be ${rule.integer ? 'an integer' : 'a number'} in [${rule.min}, ${rule.max}], got ${String(value)}`,
      );
    }
    (out as unknown as Record<string, number>)[key] = value;
  }
  if (out.minHamming > out.bits)
    throw new Error(`detector option ids.minHamming (${out.minHamming}) must be at most ids.bits (${out.bits})`);
  if (out.enabled && makeIdSet(out.bits, out.minHamming).codes.length === 0) {
    throw new Error(
      `detector option ids: ${out.bits} bits at Hamming distance ${out.minHamming} give no IDs; lower ids.minHamming or raise ids.bits`,
    );
  }
  return out;
}

/** The fields decodeIds writes on a target. */
export interface IdFields {
  /** Decoded marker ID, or null = unknown (see idReason). Absent when ID decoding is off. */
  id?: number | null;
  /** 0..1 confidence of the read (also given for unknown reads; 0 when nothing was read). */
  idConfidence?: number;
  /** 'ok', or why the ID is unknown: 'small' (radius < ids.minRadiusPx), 'outside' (band leaves the frame), 'lowContrast' (no code band: a plain roundel), 'lowConfidence', 'notInSet'. */
  idReason?: DecodeReason;
  /** Image direction of the code's zero phase from the band centre, atan2(dv, du), rad (decoded targets only). */
  yaw?: number;
  /** Where the code was read (decoded targets only): input of choosePoseByCode / resolvePoseByCode / codeYawInPlane. */
  code?: CodeGeometry;
}

interface DecodableTarget extends IdFields {
  outer: { cx: number; cy: number; a: number; b: number; angle: number };
  inner: { cx: number; cy: number; a: number; b: number; angle: number };
  ringBrightness: number;
  discBrightness: number;
}

/** Decodes every target in place (id, idConfidence, idReason, yaw, code). `luma` is width x height, row stride `stride`. */
export function decodeIds(
  luma: Uint8Array,
  width: number,
  height: number,
  targets: DecodableTarget[],
  ids: IdOptions,
  marker: { innerDiameterM: number; outerDiameterM: number },
  stride = width,
): void {
  if (targets.length === 0) return;
  const opts = decodeOptionsFor(ids, marker, stride);
  if (luma.length < stride * (height - 1) + width)
    throw new Error(`decodeIds: luma has ${luma.length} bytes, too short for ${width}x${height} with stride ${stride}`);
  for (const t of targets) {
    const d = decodeChecked(luma, width, height, t, opts);
    t.id = d.id;
    t.idConfidence = d.confidence;
    t.idReason = d.reason;
    // (fresh targets every frame: yaw and code are simply not set when unknown; `delete` would slow every later access)
    if (d.id !== null && d.imageYawRad !== null && d.geometry) {
      t.yaw = d.imageYawRad;
      t.code = d.geometry;
    }
  }
}

let lastDecode: { key: string; opts: DecodeOptions } | undefined;

/** The decode options for these settings, built (ID set and all) only when they change, not every frame. */
function decodeOptionsFor(ids: IdOptions, marker: { innerDiameterM: number; outerDiameterM: number }, stride: number): DecodeOptions {
  const key = `${ids.bits}/${ids.minHamming}/${ids.minRadiusPx}/${ids.minConfidence}/${marker.innerDiameterM}/${marker.outerDiameterM}/${stride}`;
  if (lastDecode?.key !== key) {
    const idSet: IdSet = makeIdSet(ids.bits, ids.minHamming);
    lastDecode = {
      key,
      opts: completeDecodeOptions({
        idSet,
        innerDiameterM: marker.innerDiameterM,
        outerDiameterM: marker.outerDiameterM,
        minOuterRadiusPx: ids.minRadiusPx,
        minConfidence: ids.minConfidence,
        stride,
      }),
    };
  }
  return lastDecode.opts;
}

/** Camera functions the pose helpers need: camera-frame point → distorted pixel, and distorted pixel → normalized ray (x, y, 1). */
export interface CodeCamera {
  project: (p: [number, number, number]) => [number, number];
  unproject: (u: number, v: number) => [number, number];
}

/** Options of resolvePoseByCode. */
export interface ResolvePoseOptions {
  /**
   * The conic pose's own cue, px: how far the inner ellipse's predicted centre is from the outer one's for
   * [primary, alternative] (geometry's CirclePose.discriminationPx); weighed with the code's transitions when given.
   */
  discriminationPx?: [number, number];
  /** 1-σ noise of that cue, px (default 0.03: 64-ray edge fits of 20–60 px rings under blur and noise). */
  discriminationSigmaPx?: number;
  /** Weight of the code's log-likelihood ratio next to the inner-ellipse cue's (default 0.5: its transition noise is correlated). */
  codeWeight?: number;
  /** The normal is the mix w·primary + (1 − w)·alternative, w = 1 / (1 + e^(−softness·LLR)) (default 0.5; Infinity = pick one). */
  softness?: number;
}

/** What resolvePoseByCode decided. */
export interface ResolvedPose {
  /** Camera-frame centre (m) and unit normal toward the camera of the chosen solution (or of the mean of both). */
  position: [number, number, number];
  normal: [number, number, number];
  /** 0 = primary, 1 = alternative (weight ≥ 0.9), -1 = a mix of both (they could not be told apart; their normals are then a few degrees apart). */
  index: 0 | 1 | -1;
  /** Weight of the primary solution in the mix, 0..1. */
  weight: number;
  /** Log-likelihood ratio primary : alternative from the code (and discriminationPx); > 0 favours primary. */
  llr: number;
  /** Yaw of the code's zero phase in the resolved plane (frame as TruthMarker.yawRad); null without a decoded code. */
  yawRad: number | null;
  /** RMS misfit of each solution's predicted code transitions, px (null without a decoded code). */
  residualsPx: [number, number] | null;
}

const vec3 = (p: ArrayLike<number>): [number, number, number] => [p[0], p[1], p[2]];

/**
 * Chooses between the two solutions of the conic pose (`primary`, e.g. ellipseToPose's pick, and its `alternative`)
 * with the decoded code's transitions (each solution predicts them differently under perspective) and, when given,
 * geometry's inner-ellipse cue: the two log-likelihood ratios add up, and the reported plane is the posterior mix of
 * both solutions — one of them when the evidence is clear, in between when it is not (nearly fronto-parallel
 * markers, whose two solutions are mirror images a few degrees either side of the line of sight). Without a decoded
 * code only the inner-ellipse cue is used. yawRad: the code's yaw in the resolved plane.
 */
export function resolvePoseByCode(
  target: IdFields,
  primary: PlanePose,
  alternative: PlanePose,
  camera: CodeCamera,
  opts: ResolvePoseOptions = {},
): ResolvedPose {
  const sd = opts.discriminationSigmaPx ?? 0.03,
    wc = opts.codeWeight ?? 0.5,
    k = opts.softness ?? 0.5;
  if (!(sd > 0)) throw new Error(`discriminationSigmaPx: expected a number > 0 px, got ${sd}`);
  if (!(wc >= 0)) throw new Error(`codeWeight: expected a number >= 0, got ${wc}`);
  if (!(k > 0)) throw new Error(`softness: expected a number > 0 (Infinity = pick one), got ${k}`);
  const g = target.id !== null && target.id !== undefined ? target.code : undefined;
  let llr = 0,
    residualsPx: [number, number] | null = null;
  if (g) {
    const [r0, r1] = codePoseResiduals(g, [primary, alternative], camera.project, camera.unproject);
    residualsPx = [r0, r1];
    if (Number.isFinite(r0) && Number.isFinite(r1)) {
      // Gaussian transition noise with the variance the two fits share; n transitions each
      const s2 = Math.max(1e-4, 0.5 * (r0 * r0 + r1 * r1));
      llr += (wc * g.transitionK.length * (r1 * r1 - r0 * r0)) / (2 * s2);
    }
  }
  const dp = opts.discriminationPx;
  if (dp && Number.isFinite(dp[0]) && Number.isFinite(dp[1])) llr += (dp[1] * dp[1] - dp[0] * dp[0]) / (2 * sd * sd);
  // posterior weight of the primary solution; the reported plane mixes both by it (nearly fronto-parallel markers:
  // the two are mirror images a few degrees either side of the line of sight, and the mix errs by less than a wrong pick)
  const weight = llr === 0 ? 0.5 : 1 / (1 + Math.exp(-Math.min(700, Math.max(-700, k * llr))));
  const n = [0, 1, 2].map((q) => weight * primary.normal[q] + (1 - weight) * alternative.normal[q]);
  const l = Math.hypot(n[0], n[1], n[2]);
  const normal: [number, number, number] = l > 1e-9 ? [n[0] / l, n[1] / l, n[2] / l] : vec3(primary.normal);
  const position = [0, 1, 2].map((q) => weight * primary.position[q] + (1 - weight) * alternative.position[q]) as [number, number, number];
  const index: 0 | 1 | -1 = weight >= 0.9 ? 0 : weight <= 0.1 ? 1 : -1;
  const yawRad = g ? codeYawInPlane(g, { position, normal }, camera.unproject) : null;
  return { position, normal, index, weight, llr, yawRad, residualsPx };
}
