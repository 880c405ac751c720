import { createRng, projectPoint, renderScene, rotationFromTiltYaw, type RenderedFrame } from '@roundel/scene';
import type { CameraModel, Vec2, Vec3 } from '../types.ts';

export interface ViewSetOptions {
  rows: number;
  cols: number;
  spacingM: number;
  dotDiameterM: number;
  seed: number;
  blurSigmaPx: number;
  noiseSigma: number;
  supersample: number;
}

const defaults: ViewSetOptions = {
  rows: 11,
  cols: 4,
  spacingM: 0.02,
  dotDiameterM: 0.01,
  seed: 7,
  blurSigmaPx: 0.7,
  noiseSigma: 1.5,
  supersample: 4,
};

export interface RenderedView {
  frame: RenderedFrame;
  truthPx: Vec2[];
  position: Vec3;
  R: number[];
  tiltDeg: number;
}

/** Poses of a 3×3 sweep of the image with tilts 0–40° about varied axes; every dot at least `marginPx` inside the frame. */
export function viewPoses(cam: CameraModel, count: number, o: ViewSetOptions): { position: Vec3; R: number[]; tiltDeg: number }[] {
  const rng = createRng(o.seed);
  const w = (2 * o.cols - 1) * o.spacingM,
    h = (o.rows - 1) * o.spacingM;
  const diag = Math.hypot(w, h);
  const poses: { position: Vec3; R: number[]; tiltDeg: number }[] = [];
  const cells: Vec2[] = [];
  for (let r = 0; r < 3; r++) for (let c = 0; c < 3; c++) cells.push([(c + 0.5) / 3, (r + 0.5) / 3]);
  for (let k = 0; poses.length < count && k < count * 200; k++) {
    const cell = cells[poses.length % 9];
    const tiltDeg = poses.length === 0 ? 0 : [15, 40, 30, 35, 25, 40][poses.length % 6];
    const size = rng.uniform(0.4, 0.6) * Math.min(cam.width, cam.height);
    const Z = (diag * cam.fx) / size;
    const u = cam.width * (cell[0] + rng.uniform(-0.1, 0.1)),
      v = cam.height * (cell[1] + rng.uniform(-0.1, 0.1));
    const position: Vec3 = [((u - cam.cx) / cam.fx) * Z, ((v - cam.cy) / cam.fy) * Z, Z];
    const R = rotationFromTiltYaw(
      (tiltDeg * Math.PI) / 180,
      rng.uniform(0, 2 * Math.PI),
      rng.uniform(-0.6, 0.6) + (rng() < 0.3 ? Math.PI / 2 : 0),
    );
    const pts = gridPointsCam(position, R, o);
    const dotPx = (o.dotDiameterM * cam.fx) / Z;
    const m = dotPx + (o.spacingM * cam.fx) / Z + 3;
    const ok = pts.every((p) => {
      const [pu, pv] = projectPoint(cam, p);
      return Number.isFinite(pu) && pu > m && pv > m && pu < cam.width - 1 - m && pv < cam.height - 1 - m;
    });
    if (ok) poses.push({ position, R, tiltDeg });
  }
  if (poses.length < count) throw new Error(`viewPoses: could only place ${poses.length} of ${count} views`);
  return poses;
}

/** Dot centres in the camera frame (scene layout: grid centred on `position`), OpenCV order. */
export function gridPointsCam(position: Vec3, R: number[], o: Pick<ViewSetOptions, 'rows' | 'cols' | 'spacingM'>): Vec3[] {
  const s = o.spacingM,
    ox = ((2 * (o.cols - 1) + 1) * s) / 2,
    oy = ((o.rows - 1) * s) / 2;
  const out: Vec3[] = [];
  for (let i = 0; i < o.rows; i++)
    for (let j = 0; j < o.cols; j++) {
      const x = (2 * j + (i % 2)) * s - ox,
        y = i * s - oy;
      out.push([position[0] + R[0] * x + R[1] * y, position[1] + R[3] * x + R[4] * y, position[2] + R[6] * x + R[7] * y]);
    }
  return out;
}

export function renderGridView(
  cam: CameraModel,
  pose: { position: Vec3; R: number[] },
  o: Partial<ViewSetOptions> = {},
  seed = 1,
): RenderedFrame {
  const p = { ...defaults, ...o };
  return renderScene({
    camera: cam,
    objects: [
      {
        kind: 'circleGrid',
        position: pose.position,
        R: pose.R,
        rows: p.rows,
        cols: p.cols,
        spacingM: p.spacingM,
        dotDiameterM: p.dotDiameterM,
      },
    ],
    blurSigmaPx: p.blurSigmaPx,
    noiseSigma: p.noiseSigma,
    supersample: p.supersample,
    seed,
  });
}

/** `count` rendered views in varied poses covering the frame. */
export function renderViewSet(cam: CameraModel, count: number, o: Partial<ViewSetOptions> = {}): RenderedView[] {
  const p = { ...defaults, ...o };
  return viewPoses(cam, count, p).map((pose, k) => {
    const frame = renderGridView(cam, pose, p, p.seed * 100 + k);
    return { frame, truthPx: frame.grids[0].imagePointsPx, position: pose.position, R: pose.R, tiltDeg: pose.tiltDeg };
  });
}
