import { slotOffsetM, type GridConfig, type Pose2, type WorldFrame } from '@roundel/protocol';

/** Least-squares rigid 2D transform b ≈ R(theta)·a + t (Kabsch in the plane); rms in the units of the points. */
export function fitRigid2D(a: [number, number][], b: [number, number][]): Pose2 & { rms: number } {
  if (a.length !== b.length || a.length < 2)
    throw new Error(`fitRigid2D needs at least 2 point pairs of equal count, got ${a.length} and ${b.length}`);
  const n = a.length;
  const ca = [0, 0],
    cb = [0, 0];
  for (let i = 0; i < n; i++) {
    ca[0] += a[i][0] / n;
    ca[1] += a[i][1] / n;
    cb[0] += b[i][0] / n;
    cb[1] += b[i][1] / n;
  }
  let sCos = 0,
    sSin = 0;
  for (let i = 0; i < n; i++) {
    const ax = a[i][0] - ca[0],
      ay = a[i][1] - ca[1],
      bx = b[i][0] - cb[0],
      by = b[i][1] - cb[1];
    sCos += ax * bx + ay * by;
    sSin += ax * by - ay * bx;
  }
  const theta = Math.atan2(sSin, sCos);
  const c = Math.cos(theta),
    s = Math.sin(theta);
  const tx = cb[0] - (c * ca[0] - s * ca[1]);
  const ty = cb[1] - (s * ca[0] + c * ca[1]);
  let sq = 0;
  for (let i = 0; i < n; i++) {
    const x = c * a[i][0] - s * a[i][1] + tx - b[i][0];
    const y = s * a[i][0] + c * a[i][1] + ty - b[i][1];
    sq += x * x + y * y;
  }
  return { theta, tx, ty, rms: Math.sqrt(sq / n) };
}

/** a then b: (b ∘ a)(p) = b(a(p)). */
export function composePose2(b: Pose2, a: Pose2): Pose2 {
  const c = Math.cos(b.theta),
    s = Math.sin(b.theta);
  return { theta: a.theta + b.theta, tx: c * a.tx - s * a.ty + b.tx, ty: s * a.tx + c * a.ty + b.ty };
}

export type WorldFrameResult = { ok: true; worldFrame: WorldFrame; rmsM?: number } | { ok: false; message: string };

/**
 * Fills in `transform` (origin camera floor frame → world): originCamera = the origin slot's footprint,
 * manual = as given, fourMarkers = fitted to the tracked positions of the four markers (which are in the
 * current world frame `current`) so they land on (0,0), (sx,0), (0,sy), (sx,sy).
 */
export function resolveWorldFrame(
  wf: WorldFrame,
  grid: GridConfig,
  current: Pose2,
  tracks: { targetId: string; position: [number, number, number] }[],
): WorldFrameResult {
  if (wf.source === 'manual') {
    if (!wf.transform) return { ok: false, message: 'a manual world frame needs transform { theta, tx, ty }' };
    return { ok: true, worldFrame: wf };
  }
  if (wf.source === 'originCamera') {
    const [ox, oy] = slotOffsetM(grid, wf.originSlot);
    return { ok: true, worldFrame: { ...wf, transform: { theta: 0, tx: -ox, ty: -oy } } };
  }
  if (!wf.targetIds || !wf.sizeM)
    return { ok: false, message: 'a four-marker world frame needs targetIds (4, at (0,0), (1,0), (0,1), (1,1)) and sizeM [x, y]' };
  const [sx, sy] = wf.sizeM;
  const ideal: [number, number][] = [
    [0, 0],
    [sx, 0],
    [0, sy],
    [sx, sy],
  ];
  const seen: [number, number][] = [];
  const missing: string[] = [];
  for (const id of wf.targetIds) {
    const t = tracks.find((x) => x.targetId === id);
    if (t) seen.push([t.position[0], t.position[1]]);
    else missing.push(id);
  }
  if (missing.length) return { ok: false, message: `targets ${missing.join(', ')} are not tracked now; all four markers must be visible` };
  const fit = fitRigid2D(seen, ideal);
  const scale = Math.max(sx, sy);
  if (fit.rms > 0.1 * scale)
    return {
      ok: false,
      message: `the four markers do not form a ${sx} × ${sy} m rectangle (rms ${fit.rms.toFixed(3)} m); check targetIds order and sizeM`,
    };
  return { ok: true, worldFrame: { ...wf, transform: composePose2(fit, current) }, rmsM: fit.rms };
}
