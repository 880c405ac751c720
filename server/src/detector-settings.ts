// Checks of detector settings that need the detector's own code tables (the schema checks ranges only).
import { makeIdSet } from '@roundel/detector';
import type { DetectorSettings } from '@roundel/protocol';

/** Why these ID settings cannot work (no IDs at that bit count and Hamming distance), or null when they can. */
export function idSettingsProblem(d: Pick<DetectorSettings, 'idBits' | 'idMinHamming'>): string | null {
  const n = makeIdSet(d.idBits, d.idMinHamming).codes.length;
  if (n > 0) return null;
  return `detector: ${d.idBits}-bit codes at Hamming distance ${d.idMinHamming} give no IDs; lower idMinHamming or raise idBits`;
}
