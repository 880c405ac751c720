// Tracks: births, the moment's fusion of simultaneous views (inverse variance), the constant-velocity filter
// (kalman.ts), marker IDs (id-vote.ts), each camera's recent views, and the poses published from them.
import type { Pose } from '@roundel/protocol';
import { fuseGaussian, type Pose3, solveLinear, transformPoint, type Vec3 } from '@roundel/geometry';
import { event } from './cameras.ts';
import { IdVote } from './id-vote.ts';
import { initState, positionCovariance, predict, update } from './kalman.ts';
import type { LagView } from './lag.ts';
import type { Slot } from './grid.ts';
import { holdFor, releaseHeld } from './reorder.ts';
import type { Camera, CoordCore, Det, Measurement, StepResult, Track, TrackInfo } from './types.ts';

/** A frame older than the track's estimate by up to this is fused into it (moved forward along the velocity), ms; older ones are dropped. */
export const MAX_LATE_MS = 500;

/** Views per camera and track are kept this long, ms (lag estimation needs ± 150 ms around another camera's view). */
const VIEW_HISTORY_MS = 400;

/** A published yaw without a new reading is held this long, ms. */
const YAW_HOLD_MS = 500;

export function pixelTrack(id: string): Track {
  return {
    id,
    confirmed: false,
    hits: 0,
    vote: new IdVote(),
    yawTimeMs: -Infinity,
    base: undefined,
    state: initState(0, [0, 0, 0], [1, 1, 1]),
    group: { timeMs: 0, meas: [] },
    lastReceiveMs: 0,
    lastSlot: '',
    lost: false,
    lostAtMs: 0,
    ring: 0,
    pixelOnly: true,
  };
}

/**
 * Fusion + filter, births, recoveries for the detections of one frame (det.track set by association; undefined: a new
 * track). Pushes the poses of the confirmed tracks it updated, and their events.
 */
export function updateTracks(
  core: CoordCore,
  cam: Camera,
  slot: Slot | undefined,
  dets: Det[],
  times: { reportedMs: number; captureMs: number; lagMs: number },
  receiveTimeMs: number,
  out: StepResult,
): void {
  const s = core.settingsValue;
  const { reportedMs, captureMs, lagMs } = times;
  const q = s.fusion.accelNoiseMps2 ** 2;
  for (const d of dets) {
    if (!d.z || !slot || d.duplicate) continue;
    let track = d.track;
    const m: Measurement = { slot: cam.slot, z: d.z, r: d.r, timeMs: captureMs };
    if (!track) {
      track = {
        id: `tentative${core.nextTentative++}`,
        confirmed: false,
        hits: 0,
        vote: new IdVote(),
        yawTimeMs: -Infinity,
        base: undefined,
        state: initState(captureMs, d.z, d.r),
        group: { timeMs: captureMs, meas: [] },
        lastReceiveMs: receiveTimeMs,
        lastSlot: '',
        lost: false,
        lostAtMs: 0,
        ring: 0,
      };
      core.trackList.push(track);
    }
    if (track.lost) {
      // Restart the filter where the target reappeared.
      track.base = undefined;
      track.group = { timeMs: captureMs, meas: [] };
    }
    if (d.id !== undefined && d.id === track.markerId && d.yawWorld !== undefined) m.yaw = d.yawWorld;
    // a view newer than what a later camera that still sees the track has sent waits for it (reorder.ts)
    const hold = holdFor(core, track, m, receiveTimeMs);
    if (hold) (track.held ??= []).push({ m, ...hold });
    else {
      releaseHeldViews(core, track, m.timeMs, receiveTimeMs, out);
      if (!addMeasurement(core, track, m, q)) continue;
    }
    recordView(core, track, cam.slot, { timeMs: reportedMs, z: d.z });
    track.hits++;
    track.lastReceiveMs = receiveTimeMs;
    moveTrack(core, track, cam.slot);
    d.track = track;
    if (d.id !== undefined) {
      track.vote.add(d.id, d.conf ?? 1, captureMs, s.tracking);
      const voted = track.vote.decide(s.tracking, (id) => {
        const holder = core.tracksByMarker.get(id);
        return !!holder && holder !== track && !holder.lost;
      });
      if (voted !== track.markerId && voted !== undefined) {
        const before = track.id,
          wasConfirmed = track.confirmed;
        setMarker(core, track, voted);
        if (wasConfirmed && track.id !== before)
          event(out, receiveTimeMs, 'renamed', cam, `${before} reads marker ID ${voted}: published as ${track.id} from now on`, [
            before,
            track.id,
          ]);
        if (d.yawWorld !== undefined) m.yaw = d.yawWorld;
      }
    }
    const waitForId = track.markerId === undefined && track.vote.reads > 0 && track.hits < s.tracking.confirmHits + s.tracking.idWaitHits;
    if (!track.confirmed && track.hits >= s.tracking.confirmHits && !waitForId) {
      track.confirmed = true;
      track.id = track.markerId !== undefined ? `m${track.markerId}` : `t${core.nextTrackNumber++}`;
    }
    if (track.lost) {
      track.lost = false;
      track.ring = 0;
      event(out, receiveTimeMs, 'recovered', cam, `${track.id} found again by ${cam.slot}`, [track.id]);
    }
    if (track.confirmed && !hold) {
      publishPose(track, receiveTimeMs, out);
      releaseHeldViews(core, track, track.group.timeMs + s.fusion.simultaneityMs, receiveTimeMs, out);
    }
  }
}

/**
 * Fuses a track's held views up to world time `upToMs` in time order (Infinity: all of them, the later camera they
 * waited for lost the track or timed out), publishing a pose for each.
 */
export function releaseHeldViews(core: CoordCore, track: Track, upToMs: number, receiveTimeMs: number, out: StepResult): void {
  const q = core.settingsValue.fusion.accelNoiseMps2 ** 2;
  releaseHeld(track, upToMs, (m) => {
    if (addMeasurement(core, track, m, q) && track.confirmed) publishPose(track, receiveTimeMs, out);
  });
}

/**
 * After a frame of `slot` (`seen`: the tracks it saw) or at a tick (`slot` null): the held views of a track whose later
 * camera sent a frame without it, or whose wait ran out, are fused now.
 */
export function releaseWaiting(core: CoordCore, slot: string | null, seen: Set<Track>, nowMs: number, out: StepResult): void {
  for (const t of core.trackList) {
    const held = t.held;
    if (!held?.length) continue;
    if (held.some((h) => nowMs >= h.untilMs || (h.waitSlot === slot && !seen.has(t)))) releaseHeldViews(core, t, Infinity, nowMs, out);
  }
}

/** The track's pose at its current moment, pushed to `out`. */
function publishPose(track: Track, receiveTimeMs: number, out: StepResult): void {
  // a late camera's pose is published at the time its frame shows the world (capture − lag), never extrapolated
  // to the time the frame reports: a prediction over 100+ ms misses every start, stop and end of acceleration
  const st = track.state;
  const pose: Pose = {
    targetId: track.id,
    position: [st.position[0], st.position[1], st.position[2]],
    velocity: [st.velocity[0], st.velocity[1], st.velocity[2]],
    covariance: positionCovariance(st),
    cameras: track.group.meas.length === 1 ? [track.group.meas[0].slot] : [...new Set(track.group.meas.map((x) => x.slot))],
    latencyMs: Math.max(0, receiveTimeMs - st.timeMs),
    timeMs: st.timeMs,
  };
  if (track.markerId !== undefined) {
    pose.markerId = track.markerId;
    pose.idConfidence = track.vote.share(track.markerId);
    let sx = 0,
      sy = 0;
    for (const x of track.group.meas)
      if (x.yaw !== undefined) {
        sx += Math.cos(x.yaw);
        sy += Math.sin(x.yaw);
      }
    if (sx !== 0 || sy !== 0) {
      track.yaw = Math.atan2(sy, sx);
      track.yawTimeMs = track.group.timeMs;
    }
    if (track.yaw !== undefined && st.timeMs - track.yawTimeMs <= YAW_HOLD_MS) pose.yaw = track.yaw;
  }
  out.poses.push(pose);
}

/** Adds a measurement to the track's current moment (fusing simultaneous cameras by inverse variance) and refilters. */
export function addMeasurement(core: CoordCore, track: Track, m: Measurement, q: number): boolean {
  const win = core.settingsValue.fusion.simultaneityMs;
  let g = track.group;
  if (g.meas.length > 0 && m.timeMs < g.timeMs - win) {
    // A late frame: older than the current estimate (another camera's later frame came first, or this camera's
    // frames show the world later than the others'). It joins the current moment, moved forward along the velocity
    // (fusion below) with the variance that adds; a newer frame of the same camera replaces its older one.
    const lateS = (g.timeMs - m.timeMs) / 1000;
    if (lateS * 1000 > MAX_LATE_MS) return false;
    const own = g.meas.findIndex((x) => x.slot === m.slot);
    if (own >= 0) {
      if (g.meas[own].timeMs >= m.timeMs) return false;
      g.meas.splice(own, 1);
    }
    const cov = (track.base ?? track.state).cov;
    m = { ...m, r: [0, 1, 2].map((k) => m.r[k] + cov[k][2] * lateS * lateS + (q * lateS ** 3) / 3) as Vec3 };
  } else {
    const sameMoment = g.meas.length > 0 && Math.abs(m.timeMs - g.timeMs) <= win && !g.meas.some((x) => x.slot === m.slot);
    if (!sameMoment) {
      if (g.meas.length) track.base = track.state;
      g = track.group = { timeMs: m.timeMs, meas: [] };
    }
  }
  g.meas.push(m);
  const vel = track.base ? track.base.velocity : [0, 0, 0];
  let z = m.z,
    r = m.r;
  if (g.meas.length > 1) {
    const means: Vec3[] = g.meas.map((x) => {
      const dt = (x.timeMs - g.timeMs) / 1000;
      return [x.z[0] - vel[0] * dt, x.z[1] - vel[1] * dt, x.z[2] - vel[2] * dt];
    });
    const f = fuseGaussian(
      means,
      g.meas.map((x) => x.r),
    );
    z = f.mean;
    r = f.variance;
  }
  track.state = track.base ? update(predict(track.base, g.timeMs, q), z, r) : initState(g.timeMs, z, r);
  return true;
}

/** Keeps this camera's new view of the track (and forgets views older than VIEW_HISTORY_MS). */
export function recordView(core: CoordCore, track: Track, slot: string, view: LagView): void {
  if (track.pixelOnly) return;
  const views = (track.views ??= new Map());
  let mine = views.get(slot);
  if (!mine) views.set(slot, (mine = []));
  const prev = mine.at(-1);
  if (prev && view.timeMs <= prev.timeMs) return;
  mine.push(view);
  core.lag.observe(views, slot, prev);
  // older than VIEW_HISTORY_MS in world time (each camera's lag taken off: a late camera's views are stamped later)
  const nowWorld = view.timeMs - (core.lagInUse.get(slot) ?? 0);
  for (const [id, list] of views) {
    const lag = core.lagInUse.get(id) ?? 0;
    while (list.length && list[0].timeMs - lag < nowWorld - VIEW_HISTORY_MS) list.shift();
    if (!list.length) views.delete(id);
  }
}

/**
 * A camera's pose changed (a registration): its recent views and the tracks it alone follows move with it, so the
 * next frame lands where the track is (a re-registration never splits a track).
 */
export function moveCameraViews(core: CoordCore, slot: string, delta: Pose3): void {
  const move = (z: Vec3): Vec3 => transformPoint(delta, z);
  for (const t of core.trackList) {
    const mine = t.views?.get(slot);
    if (mine) for (const v of mine) v.z = move(v.z);
    for (const h of t.held ?? []) if (h.m.slot === slot) h.m.z = move(h.m.z);
    const g = t.group.meas;
    if (!g.length || g.some((m) => m.slot !== slot)) continue;
    for (const m of g) m.z = move(m.z);
    for (const st of [t.state, t.base]) {
      if (!st) continue;
      st.position = move(st.position);
      const v = st.velocity,
        R = delta.R;
      st.velocity = [
        R[0] * v[0] + R[1] * v[1] + R[2] * v[2],
        R[3] * v[0] + R[4] * v[1] + R[5] * v[2],
        R[6] * v[0] + R[7] * v[1] + R[8] * v[2],
      ];
    }
  }
}

export function forgetTrack(core: CoordCore, t: Track): void {
  for (const cam of core.cameras.values()) cam.inView.delete(t);
  core.tracksBySlot.get(t.lastSlot)?.delete(t);
  if (t.markerId !== undefined && core.tracksByMarker.get(t.markerId) === t) core.tracksByMarker.delete(t.markerId);
}

export function moveTrack(core: CoordCore, t: Track, slot: string): void {
  if (t.lastSlot === slot) return;
  core.tracksBySlot.get(t.lastSlot)?.delete(t);
  t.lastSlot = slot;
  let set = core.tracksBySlot.get(slot);
  if (!set) core.tracksBySlot.set(slot, (set = new Set()));
  set.add(t);
}

/** The marker ID a track stands for in association: its voted one, else its leading read (undefined: none). */
export function trackMarker(t: Track): number | undefined {
  return t.markerId ?? t.vote.leader()?.id;
}

/** Gives a track its (new) marker ID; a lost track that held that ID is merged away (this one is the marker now). */
export function setMarker(core: CoordCore, track: Track, id: number): void {
  const holder = core.tracksByMarker.get(id);
  if (holder && holder !== track) {
    forgetTrack(core, holder);
    core.trackList = core.trackList.filter((x) => x !== holder);
    if (holder.confirmed) track.confirmed = true; // the marker's published name carries on
  }
  if (track.markerId !== undefined && core.tracksByMarker.get(track.markerId) === track) core.tracksByMarker.delete(track.markerId);
  track.markerId = id;
  core.tracksByMarker.set(id, track);
  if (track.confirmed) track.id = `m${id}`;
}

/** A track without a marker ID and without a single ID read. */
export function isPlain(t: Track): boolean {
  return t.markerId === undefined && t.vote.reads === 0;
}

export function trackInfos(core: CoordCore): TrackInfo[] {
  return core.trackList.map((t) => ({
    targetId: t.id,
    markerId: t.markerId,
    confirmed: t.confirmed,
    lost: t.lost,
    hits: t.hits,
    timeMs: t.state.timeMs,
    position: [...t.state.position] as Vec3,
    velocity: [...t.state.velocity] as Vec3,
    covariance: positionCovariance(t.state),
    lastCamera: t.lastSlot,
    lastSeenMs: t.lastReceiveMs,
  }));
}
