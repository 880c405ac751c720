import { z } from 'zod';
import { Cameras, Poses } from './messages.ts';
import { HandoffEvent } from './values.ts';

// JSON Schemas (draft 2020-12) of the hub messages that Foxglove channels and MCAP recordings carry as JSON, made from
// the Zod schemas so the wire shape and the recorded shape cannot drift apart.

/** Schema names as they appear in Foxglove channels and MCAP schema records. */
export const ROUNDEL_JSON_SCHEMA_NAMES = { poses: 'roundel.Poses', cameras: 'roundel.Cameras', event: 'roundel.HandoffEvent' } as const;

let cache: Record<keyof typeof ROUNDEL_JSON_SCHEMA_NAMES, Record<string, unknown>> | null = null;

/** The JSON Schema of `poses`, `cameras` and a hand-off event, titled with ROUNDEL_JSON_SCHEMA_NAMES. */
export function roundelJsonSchemas(): Record<keyof typeof ROUNDEL_JSON_SCHEMA_NAMES, Record<string, unknown>> {
  cache ??= {
    poses: { title: ROUNDEL_JSON_SCHEMA_NAMES.poses, ...z.toJSONSchema(Poses, { unrepresentable: 'any' }) },
    cameras: { title: ROUNDEL_JSON_SCHEMA_NAMES.cameras, ...z.toJSONSchema(Cameras, { unrepresentable: 'any' }) },
    event: { title: ROUNDEL_JSON_SCHEMA_NAMES.event, ...z.toJSONSchema(HandoffEvent, { unrepresentable: 'any' }) },
  };
  return cache;
}
