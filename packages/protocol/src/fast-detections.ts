import { DetectedTarget, Detections, EdgeDistances } from './messages.ts';
import { Ellipse } from './values.ts';

// A hand-written checker for `detections`, the one message sent 30 times a second per camera. It encodes the
// same limits as the Zod schemas (messages.ts DetectedTarget/Detections, values.ts Ellipse/Vec3) and builds
// the same output (known keys only, in schema order). It is conservative: anything it does not accept goes
// to Zod's safeParse, which decides and words the error. fast-detections.test.ts proves the equivalence.

const sameKeys = (shape: object, keys: string[]) => Object.keys(shape).join() === keys.join();
/**
 * False when the schemas gained, lost or reordered a field since this checker was written: then every message
 * goes to Zod (slower, still correct) and fast-detections.test.ts fails until the checker is updated.
 */
export const FAST_DETECTIONS_ENABLED =
  sameKeys(Detections.shape, ['type', 'frameId', 'captureTimeMs', 'frameWidth', 'frameHeight', 'processingMs', 'targets']) &&
  sameKeys(DetectedTarget.shape, [
    'ellipse',
    'u',
    'v',
    'positionCam',
    'normalCam',
    'stdM',
    'edgeDistances',
    'score',
    'id',
    'idConfidence',
    'yaw',
  ]) &&
  sameKeys(Ellipse.shape, ['cx', 'cy', 'a', 'b', 'angle']) &&
  sameKeys(EdgeDistances.shape, ['left', 'right', 'top', 'bottom']);

const ANGLE_MIN = -Math.PI / 2 - 1e-9;
const ANGLE_MAX = Math.PI / 2 + 1e-9;
const MAX_TARGETS = 1000;

type Obj = Record<string, unknown>;
const isObj = (v: unknown): v is Obj => typeof v === 'object' && v !== null && !Array.isArray(v);
const isNum = (v: unknown): v is number => typeof v === 'number' && Number.isFinite(v);
const isInt = (v: unknown): v is number => typeof v === 'number' && Number.isSafeInteger(v);

function vec3(v: unknown, minZero: boolean): [number, number, number] | undefined {
  if (!Array.isArray(v) || v.length !== 3) return undefined;
  const x = v[0],
    y = v[1],
    z = v[2];
  if (!isNum(x) || !isNum(y) || !isNum(z)) return undefined;
  if (minZero && (x < 0 || y < 0 || z < 0)) return undefined;
  return [x, y, z];
}

function target(t: unknown): Detections['targets'][number] | undefined {
  if (!isObj(t)) return undefined;
  const e = t.ellipse;
  if (!isObj(e)) return undefined;
  const { cx, cy, a, b, angle } = e;
  if (!isNum(cx) || !isNum(cy) || !isNum(a) || !isNum(b) || !isNum(angle)) return undefined;
  if (!(a > 0) || !(b > 0) || angle < ANGLE_MIN || angle > ANGLE_MAX || !(a >= b * (1 - 1e-9))) return undefined;
  const { u, v, score } = t;
  if (!isNum(u) || !isNum(v) || !isNum(score) || score < 0 || score > 1) return undefined;
  let positionCam: [number, number, number] | null = null;
  if (t.positionCam !== null && !(positionCam = vec3(t.positionCam, false) ?? null)) return undefined;
  let normalCam: [number, number, number] | null = null;
  if (t.normalCam !== null && !(normalCam = vec3(t.normalCam, false) ?? null)) return undefined;
  let stdM: [number, number, number] | null = null;
  if (t.stdM !== null && !(stdM = vec3(t.stdM, true) ?? null)) return undefined;
  const d = t.edgeDistances;
  if (!isObj(d)) return undefined;
  const { left, right, top, bottom } = d;
  if (!isNum(left) || !isNum(right) || !isNum(top) || !isNum(bottom)) return undefined;
  const out: Detections['targets'][number] = {
    ellipse: { cx, cy, a, b, angle },
    u,
    v,
    positionCam,
    normalCam,
    stdM,
    edgeDistances: { left, right, top, bottom },
    score,
  };
  const { id, idConfidence, yaw } = t;
  if (id !== undefined) {
    if (!isInt(id) || id < 0 || id > 1_000_000) return undefined;
    out.id = id;
  }
  if (idConfidence !== undefined) {
    if (!isNum(idConfidence) || idConfidence < 0 || idConfidence > 1) return undefined;
    out.idConfidence = idConfidence;
  }
  if (yaw !== undefined) {
    if (!isNum(yaw)) return undefined;
    out.yaw = yaw;
  }
  return out;
}

/**
 * The parsed `detections` message when `value` (from JSON.parse) is certainly valid, else undefined
 * (then Zod decides). Same output as `Detections.parse(value)`.
 */
export function fastParseDetections(value: unknown): Detections | undefined {
  if (!FAST_DETECTIONS_ENABLED || !isObj(value) || value.type !== 'detections') return undefined;
  const { frameId, captureTimeMs, frameWidth, frameHeight, processingMs, targets } = value;
  if (!isInt(frameId) || frameId < 0 || !isNum(captureTimeMs) || !isNum(processingMs) || processingMs < 0) return undefined;
  if (!isInt(frameWidth) || frameWidth < 1 || frameWidth > 16384 || !isInt(frameHeight) || frameHeight < 1 || frameHeight > 16384)
    return undefined;
  if (!Array.isArray(targets) || targets.length > MAX_TARGETS) return undefined;
  const out: Detections['targets'] = new Array(targets.length);
  for (let i = 0; i < targets.length; i++) {
    const t = target(targets[i]);
    if (!t) return undefined;
    out[i] = t;
  }
  return { type: 'detections', frameId, captureTimeMs, frameWidth, frameHeight, processingMs, targets: out };
}
