// Automatic registration ("wanding") as the dashboard reads the hub's `registration` messages: what each overlap still
// needs, its progress colour, and the one sentence that tells the user where to move the marker next.
import type { RegistrationMessage } from '@roundel/protocol';

export type RegistrationOverlap = RegistrationMessage['overlaps'][number];
export type RegistrationCamera = RegistrationMessage['cameras'][number];

/** What an overlap needs before the hub fits it: simultaneous views and their RMS spread, m. */
export interface Needed {
  pairs: number;
  spreadM: number;
}

/** The hub's defaults (StartRegistration minPairs / minSpreadM, packages/protocol SPEC.md). */
export const DEFAULT_NEEDED: Needed = { pairs: 40, spreadM: 0.05 };

/** Overlap colours: nothing collected, part way, ready. */
export const OVERLAP_COLOURS = { empty: '#e74c3c', partial: '#f5a623', ready: '#2ecc71' } as const;

/**
 * The thresholds in force: the ones this page sent with startRegistration, else those the hub names in its reasons
 * ("12 of 40 pairs", "spread 20.0 mm < 50 mm"), else the hub's defaults.
 */
export function neededOf(m: RegistrationMessage, sent: Needed | null): Needed {
  if (sent) return sent;
  const out = { ...DEFAULT_NEEDED };
  for (const o of m.overlaps) {
    const p = /(\d+) of (\d+) pairs/.exec(o.reason);
    if (p) out.pairs = Number(p[2]);
    const s = /< (\d+(?:\.\d+)?) mm/.exec(o.reason);
    if (s) out.spreadM = Number(s[1]) / 1000;
  }
  return out;
}

/** Progress of one overlap, 0..1: the lesser of views collected and spread reached, each against what is needed; 1 when ready. */
export function overlapFraction(o: RegistrationOverlap, need: Needed): number {
  if (o.ready) return 1;
  const pairs = need.pairs > 0 ? o.pairs / need.pairs : 1;
  const spread = need.spreadM > 0 ? o.spreadM / need.spreadM : 1;
  return Math.max(0, Math.min(0.99, pairs, spread));
}

/** Colour of an overlap on the map and in the panel: red with nothing, amber part way (blending with progress), green when ready. */
export function overlapColour(o: RegistrationOverlap, need: Needed): string {
  if (o.ready) return OVERLAP_COLOURS.ready;
  return mix(OVERLAP_COLOURS.empty, OVERLAP_COLOURS.partial, overlapFraction(o, need));
}

function mix(a: string, b: string, t: number): string {
  const pa = parseInt(a.slice(1), 16),
    pb = parseInt(b.slice(1), 16);
  const ch = (s: number) => Math.round(((pa >> s) & 255) * (1 - t) + ((pb >> s) & 255) * t);
  return `#${((ch(16) << 16) | (ch(8) << 8) | ch(0)).toString(16).padStart(6, '0')}`;
}

export const overlapKey = (o: { a: string; b: string }) => `${o.a}|${o.b}`;

/** A state the user can act on, in words. */
export interface Guidance {
  text: string;
  /** The overlap to wand next (key `a|b`), or null. */
  overlap: string | null;
}

/**
 * Where to move the marker next: the first overlap that is not ready between a registered camera and one that is not
 * (the frontier grows from the origin), else the first one that is not ready; or what to do once every camera is registered.
 */
export function guidance(m: RegistrationMessage, need: Needed): Guidance {
  if (m.state === 'accepted')
    return {
      text: "Accepted: the hub stores these poses as the cameras' registrations; the map now draws the cameras there.",
      overlap: null,
    };
  if (m.state === 'cancelled')
    return {
      text: 'Registration ended without changing any camera pose (cancelled, or the grid changed). Press Start to begin again.',
      overlap: null,
    };
  const registered = new Set(m.cameras.filter((c) => c.registered).map((c) => c.slot));
  if (m.ready) {
    const worst = Math.max(0, ...m.cameras.map((c) => c.residualRmsM ?? 0));
    return {
      text: `Every camera is registered (largest residual ${(worst * 1000).toFixed(1)} mm). Check the poses and residuals below, then press Accept — or keep wanding to add views.`,
      overlap: null,
    };
  }
  const open = m.overlaps.filter((o) => !o.ready);
  const next = open.find((o) => registered.has(o.a) !== registered.has(o.b)) ?? open[0];
  if (!next) {
    const missing = m.cameras.filter((c) => !c.registered).map((c) => c.slot);
    return {
      text: `${missing.join(', ') || 'Some cameras'} share${missing.length === 1 ? 's' : ''} no overlap with a registered camera: move ${missing.length === 1 ? 'it' : 'them'} so the views overlap by a marker or more, or set the grid again.`,
      overlap: null,
    };
  }
  const where = `the overlap between ${next.a} and ${next.b}`;
  let text: string;
  if (/^(drive|stop) /.test(next.reason)) {
    // the hub's registration from the robots' passes says in words what it still needs
    text = `${next.reason[0].toUpperCase()}${next.reason.slice(1)}.`;
  } else if (next.pairs < need.pairs) {
    text = `Move the marker through ${where}: ${next.pairs} of ${need.pairs} simultaneous views so far.`;
  } else if (next.spreadM < need.spreadM) {
    text = `Move the marker across ${where}, not in one spot: spread ${(next.spreadM * 1000).toFixed(0)} mm of ${(need.spreadM * 1000).toFixed(0)} mm needed.`;
  } else if (/residual/.test(next.reason)) {
    text = `The two cameras disagree in ${where} (${next.reason}): keep a single marker flat on the floor and press Start to collect again.`;
  } else {
    text = `Keep moving the marker through ${where} (${next.reason || 'waiting for a fit'}).`;
  }
  return { text, overlap: overlapKey(next) };
}

/**
 * How far a proposed `world ← camera` pose (camera looking down) is from the slot's tape-measured grid pose: floor offset
 * in the grid frame (the origin camera's floor, metres) and yaw (degrees). `transform` = the world frame's origin-floor →
 * world transform, when set.
 */
export function offsetFromTape(
  worldFromCamera: { R: number[]; t: [number, number, number] | number[] },
  offsetM: [number, number],
  transform?: { theta: number; tx: number; ty: number },
): { dxM: number; dyM: number; dyawDeg: number } {
  const tr = transform ?? { theta: 0, tx: 0, ty: 0 };
  const c = Math.cos(tr.theta),
    s = Math.sin(tr.theta);
  const tapeX = c * offsetM[0] - s * offsetM[1] + tr.tx,
    tapeY = s * offsetM[0] + c * offsetM[1] + tr.ty;
  const wx = worldFromCamera.t[0] - tapeX,
    wy = worldFromCamera.t[1] - tapeY;
  // R = Rz(yaw) · diag(1, −1, −1) for a camera looking straight down: its first column is (cos yaw, sin yaw, 0).
  const yaw = Math.atan2(worldFromCamera.R[3], worldFromCamera.R[0]) - tr.theta;
  return { dxM: c * wx + s * wy, dyM: -s * wx + c * wy, dyawDeg: (Math.atan2(Math.sin(yaw), Math.cos(yaw)) * 180) / Math.PI };
}
