// What a printer and the person who sticks a print on a robot do to a roundel, as changes to scene objects:
// ink spread (the ring's printed radii), cut-out or thin margins, a body under a cut-out ring, a printed guide
// circle, clutter touching the ring, grey-on-grey prints. Each returns new objects; the marker's pose is unchanged.
import type { ScenePlanar, Vec3 } from './types.ts';
import { DEFAULT_INNER_DIAMETER_M, DEFAULT_OUTER_DIAMETER_M } from './objects.ts';

const outerOf = (m: ScenePlanar): number => m.outerDiameterM ?? DEFAULT_OUTER_DIAMETER_M;
const innerOf = (m: ScenePlanar): number => m.innerDiameterM ?? DEFAULT_INNER_DIAMETER_M;

function needRoundel(m: ScenePlanar, fn: string): void {
  if (!m || m.kind !== 'roundel') throw new Error(`${fn}: expected a roundel object, got ${m?.kind}`);
}

/** Unit plane normal pointing away from the camera. */
function awayNormal(m: ScenePlanar): Vec3 {
  const n: Vec3 = [m.R[2], m.R[5], m.R[8]];
  const s = n[0] * m.position[0] + n[1] * m.position[1] + n[2] * m.position[2] < 0 ? -1 : 1;
  return [s * n[0], s * n[1], s * n[2]];
}

/** The same pose moved `dM` metres along the plane normal away from the camera (negative = toward it). */
function pushed(m: ScenePlanar, dM: number): Vec3 {
  const n = awayNormal(m);
  return [m.position[0] + dM * n[0], m.position[1] + dM * n[1], m.position[2] + dM * n[2]];
}

/**
 * Ink spread: the printed ring's edges move by the same distance s into the paper (s > 0, the ink bleeds) or into
 * the ink (s < 0, a starved print), so that the printed inner/outer diameter ratio becomes ratio·(1 + ratioChange).
 * ratioChange in −0.3..0.3 (real prints: ±0.1); negative = the black ring grows. s = (r − ρ'R)/(1 + ρ') for radii
 * R, r and the new ratio ρ'. The truth then reports the printed diameters (the centre is unchanged).
 */
export function inkSpread(m: ScenePlanar, ratioChange: number): ScenePlanar {
  needRoundel(m, 'inkSpread');
  if (!(Number.isFinite(ratioChange) && Math.abs(ratioChange) <= 0.3))
    throw new Error(`inkSpread: ratioChange must be in -0.3..0.3, got ${ratioChange}`);
  const R = outerOf(m) / 2,
    r = innerOf(m) / 2;
  const target = (r / R) * (1 + ratioChange);
  const s = (r - target * R) / (1 + target);
  const paperM = m.paperM ?? 1.3 * outerOf(m);
  return { ...m, outerDiameterM: 2 * (R + s), innerDiameterM: 2 * (r - s), paperM: paperM > 0 ? Math.max(paperM, 2 * (R + s)) : 0 };
}

/** A marker cut out of its paper: marginFactor 1 = cut at the ring's outer edge (no paper at all), 1.02..1.3 = a thin square margin of paper side marginFactor·outer. */
export function cutOut(m: ScenePlanar, marginFactor = 1): ScenePlanar {
  needRoundel(m, 'cutOut');
  if (!(marginFactor >= 1 && marginFactor <= 2)) throw new Error(`cutOut: marginFactor must be in 1..2, got ${marginFactor}`);
  return { ...m, paperM: marginFactor === 1 ? 0 : marginFactor * outerOf(m) };
}

/**
 * A robot body under a marker cut out to its ring: a disc or square of `grey` (luma) and side / diameter
 * sizeFactor·outer, 2 mm behind the marker in its plane. Returns [body, marker]; give the body a colour with
 * renderPhoto's `colours`.
 */
export function onRobotBody(
  m: ScenePlanar,
  opts: { grey: number; sizeFactor?: number; shape?: 'disc' | 'square' },
): [ScenePlanar, ScenePlanar] {
  needRoundel(m, 'onRobotBody');
  const f = opts.sizeFactor ?? 2;
  if (!(f >= 1.05 && f <= 10)) throw new Error(`onRobotBody: sizeFactor must be in 1.05..10, got ${f}`);
  const size = f * outerOf(m),
    position = pushed(m, 0.002);
  const body: ScenePlanar =
    (opts.shape ?? 'disc') === 'disc'
      ? { kind: 'disc', position, R: m.R, outerDiameterM: size, ink: opts.grey, paperM: 0 }
      : { kind: 'paper', position, R: m.R, widthM: size, heightM: size, grey: opts.grey };
  return [body, cutOut(m, 1)];
}

/**
 * A thin printed circle around the ring, centred on it, of radius radiusFactor·R (1.05..1.5) and line width
 * widthFactor·outer diameter, in the marker's ink, on the marker's paper grown to hold it with a margin of
 * 0.15·outer. Drawn as a ring object carrying the paper, 0.5 mm behind the marker, which is cut out to its ring.
 * Returns [marker, guide].
 */
export function withGuideCircle(m: ScenePlanar, radiusFactor = 1.2, widthFactor = 0.012): [ScenePlanar, ScenePlanar] {
  needRoundel(m, 'withGuideCircle');
  if (!(radiusFactor >= 1.05 && radiusFactor <= 1.5))
    throw new Error(`withGuideCircle: radiusFactor must be in 1.05..1.5, got ${radiusFactor}`);
  if (!(widthFactor > 0 && widthFactor <= 0.05)) throw new Error(`withGuideCircle: widthFactor must be in (0, 0.05], got ${widthFactor}`);
  const D = outerOf(m),
    rg = (radiusFactor * D) / 2,
    w = widthFactor * D;
  const paperM = Math.max(m.paperM ?? 1.3 * D, 2 * rg + w + 0.15 * D);
  const guide: ScenePlanar = {
    kind: 'ring',
    position: pushed(m, 0.0005),
    R: m.R,
    outerDiameterM: 2 * rg + w,
    innerDiameterM: 2 * rg - w,
    paperM,
    ink: m.ink,
    paper: m.paper,
  };
  return [cutOut(m, 1), guide];
}

/**
 * Clutter touching the ring on one side: a rectangle of `grey`, depth depthFactor·outer and length lengthFactor·outer,
 * lying on the marker's paper 0.5 mm in front of it, its long edge tangent to the ring's outer edge at plane angle
 * `angleRad` (gap gapFactor·outer, default 0.002). Returns [marker, clutter].
 */
export function touchingClutter(
  m: ScenePlanar,
  opts: { grey: number; angleRad: number; depthFactor?: number; lengthFactor?: number; gapFactor?: number },
): [ScenePlanar, ScenePlanar] {
  needRoundel(m, 'touchingClutter');
  const D = outerOf(m),
    depth = (opts.depthFactor ?? 0.5) * D,
    len = (opts.lengthFactor ?? 1.5) * D,
    gap = (opts.gapFactor ?? 0.002) * D;
  const c = Math.cos(opts.angleRad),
    s = Math.sin(opts.angleRad);
  const ex: Vec3 = [m.R[0], m.R[3], m.R[6]],
    ey: Vec3 = [m.R[1], m.R[4], m.R[7]],
    n: Vec3 = [m.R[2], m.R[5], m.R[8]];
  const ax: Vec3 = [c * ex[0] + s * ey[0], c * ex[1] + s * ey[1], c * ex[2] + s * ey[2]];
  const ay: Vec3 = [-s * ex[0] + c * ey[0], -s * ex[1] + c * ey[1], -s * ex[2] + c * ey[2]];
  const d = D / 2 + gap + depth / 2,
    base = pushed(m, -0.0005);
  const position: Vec3 = [base[0] + d * ax[0], base[1] + d * ax[1], base[2] + d * ax[2]];
  const R = [ax[0], ay[0], n[0], ax[1], ay[1], n[1], ax[2], ay[2], n[2]];
  return [m, { kind: 'paper', position, R, widthM: depth, heightM: len, grey: opts.grey }];
}

/** A grey print: ink and paper grey levels (e.g. 60 on 140, or 90 on 150). */
export function greyPrint(m: ScenePlanar, ink: number, paper: number): ScenePlanar {
  needRoundel(m, 'greyPrint');
  if (!(ink >= 0 && paper <= 255 && ink < paper)) throw new Error(`greyPrint: need 0 <= ink < paper <= 255, got ${ink} / ${paper}`);
  return { ...m, ink, paper };
}
