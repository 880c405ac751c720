// Hand-off: which cameras pause and resume. Per camera frame, per target in view, its edge distances (the phone's
// `edgeDistances`, from the ellipse's extent) resume the neighbour it approaches; an empty camera pauses unless a
// neighbour's target is coming, a lost track is being searched for, or every camera is held (holdAllCameras).
import type { Detections } from '@roundel/protocol';
import { activeCount, clearView, command } from './cameras.ts';
import { type Edge, EDGES, ringDistance, type Slot } from './grid.ts';
import { pixelTrack } from './track.ts';
import type { Camera, CoordCore, Det, InView, StepResult, Track } from './types.ts';

/** Pixel-only targets of consecutive frames are the same when their centres are closer than this fraction of the frame width. */
const PIXEL_MATCH_FRACTION = 0.1;

const OPPOSITE: Record<Edge, Edge> = { left: 'right', right: 'left', top: 'bottom', bottom: 'top' };

function pushLimited(xs: number[], x: number, max: number): void {
  xs.push(x);
  while (xs.length > max) xs.shift();
}

function edgeLimitPx(iv: InView, e: Edge, edgeThreshold: number): number {
  return edgeThreshold * (e === 'left' || e === 'right' ? iv.frameWidth : iv.frameHeight);
}

/** The target's latest distance to edge `e` is below the threshold. */
function isNear(iv: InView, e: Edge, edgeThreshold: number): boolean {
  const hs = iv.history[e];
  return hs.length > 0 && hs[hs.length - 1] < edgeLimitPx(iv, e, edgeThreshold);
}

/** The distance to edge `e` shrank over each of the last `frames` frames. */
function isApproaching(iv: InView, e: Edge, frames: number): boolean {
  const hs = iv.history[e];
  if (hs.length < frames + 1) return false;
  for (let i = hs.length - frames; i < hs.length; i++) if (!(hs[i] < hs[i - 1])) return false;
  return true;
}

/** A camera that had targets in view left: its neighbours take over at once (recovery would, but only after lostTimeoutMs). */
export function coverFor(core: CoordCore, cam: Camera, targets: string[], nowMs: number, out: StepResult, why: string): void {
  if (!targets.length) return;
  const slot = core.slots.get(cam.slot);
  if (!slot) return;
  const nh = core.settingsValue.handoff.neighbourhood;
  for (const other of core.cameras.values()) {
    const os = core.slots.get(other.slot);
    if (other === cam || !os || !other.online || other.commanded === 'active' || ringDistance(slot, os, nh) !== 1) continue;
    command(core, out, nowMs, other, 'resume', `${cam.slot} ${why} with ${targets.join(', ')} in view`, targets);
  }
}

export function handoff(core: CoordCore, cam: Camera, slot: Slot, msg: Detections, dets: Det[], nowMs: number, out: StepResult): void {
  const h = core.settingsValue.handoff;
  const keepLen = h.approachFrames + 1;
  cam.misses = msg.targets.length ? 0 : cam.misses + 1;
  if (cam.commanded === 'paused') {
    clearView(core, cam);
    return;
  }
  // Targets without a world position: follow them in pixels so hand-off works for uncalibrated cameras too.
  let pixelCount = 0;
  const gatePx = PIXEL_MATCH_FRACTION * msg.frameWidth;
  const taken = new Set<Track>();
  for (const d of dets) {
    if (d.track || d.duplicate) continue;
    let best: Track | undefined;
    let bestD = gatePx;
    for (const [t, iv] of cam.inView) {
      if (!t.pixelOnly || taken.has(t)) continue;
      const dd = Math.hypot(iv.u - d.u, iv.v - d.v);
      if (dd < bestD) {
        bestD = dd;
        best = t;
      }
    }
    d.track = best ?? pixelTrack(`${cam.slot}_px${core.nextPixelTrack++}`);
    taken.add(d.track);
    pixelCount++;
  }
  core.pixelTargets += pixelCount - cam.pixelInView;
  cam.pixelInView = pixelCount;
  const next = new Map<Track, InView>();
  for (const d of dets) {
    if (!d.track || next.has(d.track)) continue;
    const iv = cam.inView.get(d.track) ?? {
      history: { left: [], right: [], top: [], bottom: [] },
      u: 0,
      v: 0,
      frameWidth: 0,
      frameHeight: 0,
    };
    iv.u = d.u;
    iv.v = d.v;
    iv.frameWidth = msg.frameWidth;
    iv.frameHeight = msg.frameHeight;
    for (const e of EDGES) pushLimited(iv.history[e], d.edges[e], keepLen);
    next.set(d.track, iv);
  }
  // A target that left this view near an edge it shares with a neighbour is heading into that neighbour: it stays on
  // while no camera sees the target (until it is lost), however long the blind strip between the views or its lag
  for (const [t, iv] of cam.inView) {
    if (next.has(t) || t.pixelOnly) continue;
    for (const e of EDGES) {
      const nb = slot.edgeNeighbours[e];
      if (nb && isNear(iv, e, h.edgeThreshold)) t.incoming = { slot: nb, atMs: nowMs };
    }
  }
  for (const t of next.keys()) t.incoming = undefined;
  cam.inView = next;

  // Resume neighbours a target approaches.
  for (const [track, iv] of next) {
    const label = track.confirmed ? track.id : track.pixelOnly ? 'a target (pixels only)' : 'a new target';
    const about = track.pixelOnly ? [] : [track.id];
    for (const e of EDGES) {
      const nb = slot.edgeNeighbours[e];
      if (!nb || !isNear(iv, e, h.edgeThreshold) || !isApproaching(iv, e, h.approachFrames)) continue;
      const hs = iv.history[e];
      resumeSlot(
        core,
        nb,
        nowMs,
        out,
        `${label} approaching the ${e} edge of ${slot.slotId} (${hs[hs.length - 1].toFixed(1)} px < ${edgeLimitPx(iv, e, h.edgeThreshold).toFixed(1)} px)`,
        about,
      );
    }
    if (h.neighbourhood === 8)
      for (const c of slot.corners) {
        if (
          isNear(iv, c.vertical, h.edgeThreshold) &&
          isNear(iv, c.horizontal, h.edgeThreshold) &&
          (isApproaching(iv, c.vertical, h.approachFrames) || isApproaching(iv, c.horizontal, h.approachFrames))
        )
          resumeSlot(core, c.slotId, nowMs, out, `${label} approaching the ${c.vertical}-${c.horizontal} corner of ${slot.slotId}`, about);
      }
  }

  // Pause this camera after enough empty frames.
  if (cam.misses < h.pauseAfterMisses) return;
  let confirmed = 0;
  for (const t of core.trackList) if (t.confirmed) confirmed++;
  if ((confirmed === 0 && core.pixelTargets === 0) || confirmed < core.settingsValue.tracking.expectedTargets) return; // start-up search
  if (core.holdAll) return; // a registration collects: every camera runs
  if (activeCount(core) - 1 < h.minActiveCameras) return; // never pause the last active camera(s)
  if (isWanted(core, slot)) return;
  for (const t of core.trackList)
    if (t.incoming?.slot === slot.slotId && t.confirmed && !t.lost && nowMs - t.incoming.atMs <= h.lostTimeoutMs) return;
  for (const t of core.trackList) if (t.lost && t.confirmed && inRecoveryRange(core, t, slot)) return;
  command(core, out, nowMs, cam, 'pause', `no target for ${cam.misses} frames`, []);
}

export function resumeSlot(core: CoordCore, slotId: string, nowMs: number, out: StepResult, reason: string, targets: string[]): void {
  const cam = core.cameras.get(slotId);
  if (!cam || !cam.online || cam.commanded === 'active') return;
  command(core, out, nowMs, cam, 'resume', reason, targets);
}

/** A neighbour currently sees a target within the edge threshold of the edge it shares with `slot`. */
export function isWanted(core: CoordCore, slot: Slot): boolean {
  const h = core.settingsValue.handoff;
  const sees = (nbSlot: string, e1: Edge, e2: Edge | null) => {
    const nb = core.cameras.get(nbSlot);
    if (!nb || !nb.online || nb.commanded !== 'active') return false;
    for (const iv of nb.inView.values())
      if (isNear(iv, e1, h.edgeThreshold) && (e2 === null || isNear(iv, e2, h.edgeThreshold))) return true;
    return false;
  };
  for (const e of EDGES) {
    const nb = slot.edgeNeighbours[e];
    if (nb && sees(nb, OPPOSITE[e], null)) return true;
  }
  if (h.neighbourhood === 8) for (const c of slot.corners) if (sees(c.slotId, OPPOSITE[c.vertical], OPPOSITE[c.horizontal])) return true;
  return false;
}

export function inRecoveryRange(core: CoordCore, t: Track, slot: Slot): boolean {
  const last = core.slots.get(t.lastSlot);
  if (!last) return true;
  return ringDistance(last, slot, core.settingsValue.handoff.neighbourhood) <= t.ring;
}

export function resumeRing(core: CoordCore, t: Track, ring: number, nowMs: number, out: StepResult): void {
  const last = core.slots.get(t.lastSlot);
  const nh = core.settingsValue.handoff.neighbourhood;
  for (const cam of core.cameras.values()) {
    const slot = core.slots.get(cam.slot);
    if (!slot || !cam.online || cam.commanded === 'active') continue;
    const d = last ? ringDistance(last, slot, nh) : 0;
    if (last && d > ring) continue;
    const why =
      ring === 1
        ? `recovering ${t.id}: neighbour of ${t.lastSlot}, where it was last seen`
        : `recovering ${t.id}: widening to ring ${ring} around ${t.lastSlot}`;
    command(core, out, nowMs, cam, 'resume', why, [t.id]);
  }
}
