// Association: which track each detection of a camera frame belongs to (greedy nearest neighbour in the gate, marker
// IDs weighed in; by ID beyond it; recovery of lost tracks), duplicates of one coded marker merged, and tracks seen
// side by side marked distinct.
import type { Vec3 } from '@roundel/geometry';
import { event } from './cameras.ts';
import type { Slot } from './grid.ts';
import { forgetTrack, isPlain, MAX_LATE_MS, trackMarker } from './track.ts';
import type { Camera, CoordCore, Det, StepResult, Track } from './types.ts';

/** Association cost of an ID read that agrees (−) or disagrees (+) with a track, in units of (distance / gate)². */
const ID_WEIGHT = 0.1;

/** Association also follows a camera's own views of a track when its last one is at most this old, ms. */
const OWN_VIEW_MS = 250;

/**
 * Before registration a camera's lag is not applied, and phones show the world 30–150 ms late: at a hand-off between
 * two cameras (one of them unregistered) a view is gated against the track's path up to this far either way in time,
 * ms (150 ms at 1.5 m/s is 22 cm along the travel, beyond the gate: the track split at every such hand-off).
 */
export const UNKNOWN_LAG_SLACK_MS = 200;

/** A coded track counts as seen by another camera "now" when that camera's view of it is at most this old, ms. */
const SHADOW_WINDOW_MS = 100;

/**
 * Sets det.track (undefined: a new track) for each detection of one camera frame. Returns [plain, coded] pairs:
 * plain tracks found to be a duplicate of a coded track (merge them away).
 */
export function associate(
  core: CoordCore,
  dets: Det[],
  captureMs: number,
  slot: Slot | undefined,
  camSlot: string,
  reportedMs = captureMs,
): [Track, Track][] {
  const merges: [Track, Track][] = [];
  if (!dets.length) return merges;
  const gate = core.settingsValue.fusion.matchRadiusM;
  const gate2 = gate * gate;
  const used = new Set<Track>();
  // cost = (d / gate)² in [0, 1], ∓ ID_WEIGHT·confidence when the read ID matches / contradicts the track's: the ID
  // decides between tracks that are nearly equally close (crossing robots), geometry decides otherwise (so a
  // misread still updates its own track).
  const pairs: { d: number; det: number; track: Track }[] = [];
  for (let i = 0; i < dets.length; i++) {
    const det = dets[i];
    if (!det.z) continue; // followed in pixels by handoff()
    const z = det.z;
    const consider = (t: Track) => {
      // near the track's estimate, or near where this camera's own recent views of it lead (cameras that disagree by
      // a few centimetres, from timing or placement, shake the shared estimate; each camera's own views stay smooth)
      // a track last updated long before this frame (a late camera's, its time corrected) has spread since: the gate
      // grows with the filter's predicted position variance (3 σ, at most to twice the gate)
      const spread = gate2 + predictedSpread(core, t, captureMs);
      let dPred = predictedD2(t, captureMs, z) / spread;
      if (dPred > 1 && t.lastSlot !== camSlot && !(core.registered.has(camSlot) && core.registered.has(t.lastSlot)))
        dPred = Math.min(dPred, pathD2(t, captureMs, z, UNKNOWN_LAG_SLACK_MS / 1000) / spread);
      const d2 = gate2 * Math.min(dPred, ownViewD2(t, camSlot, reportedMs, z) / gate2);
      if (d2 > gate2) return;
      const tm = det.id === undefined ? undefined : trackMarker(t);
      // a lost track is taken up only by a read of its own marker ID (or, when it has none, by an unread detection)
      if (t.lost && det.id !== undefined && tm !== det.id) return;
      const w = ID_WEIGHT * Math.min(1, Math.max(0, det.conf ?? 1));
      // live tracks first: a lost one only gets a detection no live track in the gate wants (+1 sorts it after them),
      // unless the detection reads the lost track's own marker ID (the marker is back: it is not taken by a plain track)
      const behind = t.lost && !(det.id !== undefined && tm === det.id) ? 1 : 0;
      pairs.push({ d: d2 / gate2 + (tm === undefined ? 0 : tm === det.id ? -w : w) + behind, det: i, track: t });
    };
    forNearbyTracks(core, slot, consider);
  }
  pairs.sort((a, b) => a.d - b.d);
  for (const p of pairs) {
    const det = dets[p.det];
    if (det.track || used.has(p.track)) continue;
    det.track = p.track;
    used.add(p.track);
  }
  // One coded marker in two cameras' overlap, one camera without its ID read: placement error can put the unread
  // view nearer a plain track of its own (born from earlier unread views) than the coded track the other camera
  // feeds. Within the gate of a coded track that another camera sees now, and that this camera has not seen beside
  // that plain track, the unread view joins the coded track and the plain track, a duplicate, is merged into it.
  for (const det of dets) {
    const plain = det.track;
    if (det.id !== undefined || !det.z || !plain || plain.lost || !isPlain(plain)) continue;
    const z = det.z;
    let best: Track | undefined;
    let bestD2 = gate2;
    forNearbyTracks(core, slot, (t) => {
      if (t === plain || t.lost || used.has(t) || trackMarker(t) === undefined || plain.apart?.has(t)) return;
      const g = t.group;
      if (!g.meas.length || Math.abs(g.timeMs - captureMs) > SHADOW_WINDOW_MS || g.meas.some((m) => m.slot === camSlot)) return;
      const d2 = predictedD2(t, captureMs, z);
      if (d2 <= bestD2) {
        bestD2 = d2;
        best = t;
      }
    });
    if (best) {
      det.track = best;
      used.add(best);
      merges.push([plain, best]);
    }
  }
  // By ID beyond the gate: the track of that marker, when it was lost or is within a few gates (a jump at hand-off).
  for (const det of dets) {
    if (det.track || !det.z || det.id === undefined) continue;
    const t = core.tracksByMarker.get(det.id);
    if (!t || used.has(t)) continue;
    const d = Math.hypot(t.state.position[0] - det.z[0], t.state.position[1] - det.z[1], t.state.position[2] - det.z[2]);
    if (t.lost || d < 5 * gate) {
      det.track = t;
      used.add(t);
    }
  }
  // Recovery: a detection nothing explains goes to the nearest lost track of the same kind (the target reappeared
  // elsewhere): an ID read to a track of that marker, an unread detection to an unmarked track. A read ID never
  // recovers an unmarked track: that track would be published under its plain t<n> name at the coded marker's spot
  // (and renamed there a frame later), a second track for one marker; the read starts its own track, which waits
  // for its ID and is published as m<id>.
  for (const det of dets) {
    if (det.track || !det.z) continue;
    let best: Track | undefined;
    let bestD = Infinity;
    for (const t of core.trackList) {
      if (!t.lost || used.has(t)) continue;
      if (trackMarker(t) !== det.id) continue;
      const d = Math.hypot(t.state.position[0] - det.z[0], t.state.position[1] - det.z[1], t.state.position[2] - det.z[2]);
      if (d < bestD) {
        bestD = d;
        best = t;
      }
    }
    if (best) {
      det.track = best;
      used.add(best);
    }
  }
  return merges;
}

/** Squared distance from where this camera's last views of the track lead at `timeMs` to z, m² (Infinity without recent views). */
export function ownViewD2(t: Track, camSlot: string, timeMs: number, z: Vec3): number {
  const list = t.views?.get(camSlot);
  const last = list?.at(-1);
  if (!list || !last || timeMs - last.timeMs > OWN_VIEW_MS || timeMs < last.timeMs) return Infinity;
  let vx = 0,
    vy = 0;
  const before = list.length > 1 ? list[list.length - 2] : undefined;
  if (before && last.timeMs - before.timeMs > 0 && last.timeMs - before.timeMs <= OWN_VIEW_MS) {
    vx = (last.z[0] - before.z[0]) / (last.timeMs - before.timeMs);
    vy = (last.z[1] - before.z[1]) / (last.timeMs - before.timeMs);
  }
  const dt = timeMs - last.timeMs;
  const px = last.z[0] + vx * dt - z[0],
    py = last.z[1] + vy * dt - z[1],
    pz = last.z[2] - z[2];
  return px * px + py * py + pz * pz;
}

/** Growth of a track's 3-σ floor position spread, squared, from its estimate to `timeMs` (capped at 3 gates²), m². */
export function predictedSpread(core: CoordCore, t: Track, timeMs: number): number {
  const dt = (timeMs - t.state.timeMs) / 1000;
  if (!(dt > 0.05)) return 0;
  const q = core.settingsValue.fusion.accelNoiseMps2 ** 2;
  let grow = 0;
  for (let k = 0; k < 2; k++) {
    const [, b, c] = t.state.cov[k];
    grow += 2 * dt * b + dt * dt * c + (q * dt ** 3) / 3;
  }
  return Math.min(9 * grow, 3 * core.settingsValue.fusion.matchRadiusM ** 2);
}

/** Squared distance from a track's position predicted to `timeMs` to the point z, m². */
export function predictedD2(t: Track, timeMs: number, z: Vec3): number {
  const st = t.state;
  // a late frame (another camera's later one came first) is compared with the estimate moved back to its time
  const dt = Math.max(-MAX_LATE_MS / 1000, (timeMs - st.timeMs) / 1000);
  const px = st.position[0] + st.velocity[0] * dt - z[0];
  const py = st.position[1] + st.velocity[1] * dt - z[1];
  const pz = st.position[2] + st.velocity[2] * dt - z[2];
  return px * px + py * py + pz * pz;
}

/** Squared floor distance from z to the track's predicted path within ±slackS of `timeMs` (the nearest point on it), m². */
export function pathD2(t: Track, timeMs: number, z: Vec3, slackS: number): number {
  const st = t.state;
  const dt = Math.max(-MAX_LATE_MS / 1000, (timeMs - st.timeMs) / 1000);
  const dx = z[0] - (st.position[0] + st.velocity[0] * dt),
    dy = z[1] - (st.position[1] + st.velocity[1] * dt),
    dz = z[2] - (st.position[2] + st.velocity[2] * dt);
  const v2 = st.velocity[0] ** 2 + st.velocity[1] ** 2;
  const tau = v2 > 1e-6 ? Math.min(slackS, Math.max(-slackS, (dx * st.velocity[0] + dy * st.velocity[1]) / v2)) : 0;
  return (dx - st.velocity[0] * tau) ** 2 + (dy - st.velocity[1] * tau) ** 2 + dz * dz;
}

/** Calls f for each track last seen by the slot or the 8 around it (every track when there is no slot). */
export function forNearbyTracks(core: CoordCore, slot: Slot | undefined, f: (t: Track) => void): void {
  if (!slot) for (const t of core.trackList) f(t);
  else
    for (const id of slot.around) {
      const set = core.tracksBySlot.get(id);
      if (set) for (const t of set) f(t);
    }
}

/** Plain tracks association found to duplicate a coded one are merged away (event `renamed` when one was published). */
export function mergeDuplicates(core: CoordCore, cam: Camera, merges: [Track, Track][], receiveTimeMs: number, out: StepResult): void {
  for (const [plain, coded] of merges) {
    if (plain.confirmed)
      event(
        out,
        receiveTimeMs,
        'renamed',
        cam,
        `${plain.id} merged into ${coded.id}: one marker, seen by ${cam.slot} without its ID and by ${coded.lastSlot} with it`,
        [plain.id, coded.id],
      );
    forgetTrack(core, plain);
    core.trackList = core.trackList.filter((x) => x !== plain);
  }
}

/** Tracks seen side by side in this frame are distinct markers (a later merge of the two is ruled out). */
export function markApart(core: CoordCore, dets: Det[]): void {
  const gate = core.settingsValue.fusion.matchRadiusM;
  for (let i = 0; i < dets.length; i++) {
    const a = dets[i].track;
    if (!a || a.pixelOnly || !dets[i].z) continue;
    for (let j = i + 1; j < dets.length; j++) {
      const b = dets[j].track;
      if (!b || b === a || b.pixelOnly || !dets[j].z) continue;
      const pa = a.state.position,
        pb = b.state.position;
      if (Math.hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]) > 2 * gate) continue;
      (a.apart ??= new WeakSet()).add(b);
      (b.apart ??= new WeakSet()).add(a);
    }
  }
}
