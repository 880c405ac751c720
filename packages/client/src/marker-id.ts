// Target names of coded markers: the hub publishes a track whose marker ID it has voted as `m<id>`.

/** Largest marker ID the protocol carries. */
export const MAX_MARKER_ID = 1_000_000;

/** The targetId of coded marker `id` (e.g. 3 → 'm3'), for `subscribe` / the `targets` option. */
export function markerTargetId(id: number): string {
  if (!Number.isInteger(id) || id < 0 || id > MAX_MARKER_ID)
    throw new TypeError(`markerTargetId: id must be an integer in 0..${MAX_MARKER_ID}, got ${String(id)}`);
  return `m${id}`;
}

/** The marker ID in a targetId of the form `m<id>`, or null for other names (t1, …). */
export function markerIdOf(targetId: string): number | null {
  const m = /^m(\d{1,7})$/.exec(targetId);
  if (!m) return null;
  const id = Number(m[1]);
  return id <= MAX_MARKER_ID && String(id) === m[1] ? id : null;
}
