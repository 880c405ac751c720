// Time order across cameras that show the world at different lags. A late camera's frames for a moment reach the hub
// `lag` after an on-time camera's; fused as they come, a track followed by a late camera jumps to the on-time camera's
// first view (the late camera's views in between join that newer moment), and the published times leave a hole of the
// lag where the late camera hands over (4 frames at 30 fps for 150 ms). Instead an on-time camera's view of a track
// that a later camera still sees is held until that camera's views have caught up with it (or it stops seeing the
// track: a frame without it, a pause, a timeout), and is then fused in time order: the published times stay dense and
// never go back; the price is the later camera's lag on the poses published meanwhile. Pure, no timers.
import type { CoordCore, Measurement, Track } from './types.ts';

/** A camera later than the view's by at least this holds it, ms (less leaves no hole worth a delay). */
export const HOLD_MIN_LAG_DIFF_MS = 25;
/** Slack on the later camera's catching up (frame interval, transport, the lag's error), ms. */
const HOLD_SLACK_MS = 120;

export interface HeldView {
  m: Measurement;
  /** The later camera it waits for, and the hub time it waits until at most. */
  waitSlot: string;
  untilMs: number;
}

/** The later camera a new view of `track` must wait for (null: fuse it now). */
export function holdFor(
  core: CoordCore,
  track: Track,
  m: Measurement,
  receiveTimeMs: number,
): { waitSlot: string; untilMs: number } | null {
  if (!track.views || !track.confirmed) return null;
  const win = core.settingsValue.fusion.simultaneityMs;
  const lagX = core.lagInUse.get(m.slot) ?? 0;
  let best: { waitSlot: string; untilMs: number } | null = null,
    bestD = 0;
  for (const [slot, list] of track.views) {
    if (slot === m.slot || !list.length) continue;
    const d = (core.lagInUse.get(slot) ?? 0) - lagX;
    if (d < HOLD_MIN_LAG_DIFF_MS || d <= bestD) continue;
    const cam = core.cameras.get(slot);
    if (!cam || !cam.online || cam.commanded !== 'active') continue;
    // the later camera's newest view of the track, world time: already at this moment → nothing to wait for; older
    // than that camera would be now if it still saw the track → it lost it
    const newest = list[list.length - 1].timeMs - (core.lagInUse.get(slot) ?? 0);
    if (newest >= m.timeMs - win || newest < m.timeMs - d - HOLD_SLACK_MS) continue;
    best = { waitSlot: slot, untilMs: receiveTimeMs + d + HOLD_SLACK_MS };
    bestD = d;
  }
  return best;
}

/**
 * Fuses the held views of `track` up to world time `upToMs` (all of them: Infinity) in time order, calling `apply` for
 * each (it adds the measurement and publishes the pose).
 */
export function releaseHeld(track: Track, upToMs: number, apply: (m: Measurement) => void): void {
  const held = track.held;
  if (!held?.length) return;
  held.sort((a, b) => a.m.timeMs - b.m.timeMs);
  let k = 0;
  while (k < held.length && held[k].m.timeMs <= upToMs) apply(held[k++].m);
  if (k) held.splice(0, k);
}
