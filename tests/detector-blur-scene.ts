// The motion-blur suites' scene (detector-motion-*.test.ts): the 122/50 mm pattern before a 320 × 240 camera, objects
// placed by their pixel and apparent radius, and a linear blur by its length and angle.
import { facingCamera, makeCamera, type ScenePlanar, type Vec3 } from '@roundel/scene';

export const OUTER = 0.122,
  INNER = 0.05;
export const cam = makeCamera(320, 240, { fx: 400, fy: 400, cx: 160.3, cy: 119.7 });

/**
 * A roundel (or, through `obj`, another object) of outer radius ≈ radiusPx at pixel (u, v), turned from facing the
 * camera by `tilt` rad about an axis at `azimuth` rad (facingCamera's spin 0.2).
 */
export function placed(u: number, v: number, radiusPx: number, tilt: number, azimuth: number, obj: Partial<ScenePlanar> = {}): ScenePlanar {
  const z = (cam.fx * OUTER) / 2 / radiusPx;
  const p: Vec3 = [((u - cam.cx) / cam.fx) * z, ((v - cam.cy) / cam.fy) * z, z];
  return {
    kind: 'roundel',
    position: p,
    R: facingCamera(p, tilt, azimuth, 0.2),
    outerDiameterM: OUTER,
    innerDiameterM: INNER,
    ...obj,
  } as ScenePlanar;
}

/** renderPhoto's lineBlur of `lengthPx` at `angleDeg` to the image's u axis. */
export const blur = (lengthPx: number, angleDeg: number) => ({
  dxPx: lengthPx * Math.cos((angleDeg * Math.PI) / 180),
  dyPx: lengthPx * Math.sin((angleDeg * Math.PI) / 180),
});
