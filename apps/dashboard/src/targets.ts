// What a pose says about the marker it tracks: decoded marker ID, its confidence and the heading, read defensively.
import type { Pose } from '@roundel/protocol';

/** Poses from hubs that already publish `markerId` / `idConfidence` (older protocol builds lack the fields). */
type MaybeMarker = Pose & { markerId?: unknown; idConfidence?: unknown };

/** Track ids the hub gives to tracks of a decoded marker: `m<id>`. */
const MARKER_TRACK = /^m(\d{1,7})$/;

/** The decoded marker ID: `Pose.markerId` when the hub sends it, else the number in a `m<id>` track id, else undefined. */
export function markerIdOf(p: Pose): number | undefined {
  const v = (p as MaybeMarker).markerId;
  if (typeof v === 'number' && Number.isInteger(v) && v >= 0) return v;
  const m = MARKER_TRACK.exec(p.targetId);
  return m ? Number(m[1]) : undefined;
}

/** The hub's confidence in the marker ID, 0..1, or undefined when it sends none. */
export function idConfidenceOf(p: Pose): number | undefined {
  const v = (p as MaybeMarker).idConfidence;
  return typeof v === 'number' && v >= 0 && v <= 1 ? v : undefined;
}

/** Heading about world z, radians (0 = +x, counter-clockwise), or undefined when the pose has none. */
export function headingOf(p: Pose): number | undefined {
  return typeof p.yaw === 'number' && Number.isFinite(p.yaw) ? p.yaw : undefined;
}

/** The ID label drawn beside a target: "#3". */
export const idLabel = (id: number) => `#${id}`;

/** Heading in degrees, (−180, 180], for tables and tooltips. */
export function headingDeg(yaw: number): number {
  const d = (Math.atan2(Math.sin(yaw), Math.cos(yaw)) * 180) / Math.PI;
  return d === -180 ? 180 : d;
}
