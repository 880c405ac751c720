// Run-time settings of the Coordinator: the wire's `handoff` and `fusion` groups (@roundel/protocol HandoffSettings /
// FusionSettings, same names, ranges and defaults) plus a hub-local `tracking` group that is not on the wire.
import type { FusionSettings, FusionSettingsPatch, HandoffSettings, HandoffSettingsPatch } from '@roundel/protocol';
import { DEFAULT_ID_VOTE_SETTINGS, type IdVoteSettings } from './id-vote.ts';

export interface TrackingSettings extends IdVoteSettings {
  /** A camera that sent nothing (detections or status) for this long is offline and no longer counts as active. Default 5000 ms. */
  offlineTimeoutMs: number;
  /** Pausing starts only once this many tracks are confirmed (0 = at least one); until then every camera searches. Default 0. */
  expectedTargets: number;
  /** A new track is published after this many hits; raise if clutter makes spurious tracks. Default 3. */
  confirmHits: number;
  /** A tentative (unconfirmed) track is dropped after this long without a hit. Default 300 ms. */
  tentativeTimeoutMs: number;
  /** 1-sigma position noise assumed when a detection has no stdM, metres. Default 0.01. */
  defaultStdM: number;
  /** A new track that has had marker-ID reads but no confirmed ID yet waits this many hits beyond confirmHits before it is published without one (as t<n>). Default 15. */
  idWaitHits: number;
}

export interface CoordinatorSettings {
  handoff: HandoffSettings;
  fusion: FusionSettings;
  tracking: TrackingSettings;
}
export interface CoordinatorSettingsPatch {
  handoff?: HandoffSettingsPatch;
  fusion?: FusionSettingsPatch;
  tracking?: Partial<TrackingSettings>;
}

export const DEFAULT_COORDINATOR_SETTINGS: CoordinatorSettings = Object.freeze({
  handoff: Object.freeze({
    edgeThreshold: 0.15,
    approachFrames: 3,
    pauseAfterMisses: 15,
    lostTimeoutMs: 1000,
    recoverWidenMs: 2000,
    neighbourhood: 8 as 4 | 8,
    minActiveCameras: 1,
  }),
  fusion: Object.freeze({ matchRadiusM: 0.15, simultaneityMs: 20, accelNoiseMps2: 2, dropTrackAfterMs: 5000 }),
  tracking: Object.freeze({
    offlineTimeoutMs: 5000,
    expectedTargets: 0,
    confirmHits: 3,
    tentativeTimeoutMs: 300,
    defaultStdM: 0.01,
    idWaitHits: 15,
    ...DEFAULT_ID_VOTE_SETTINGS,
  }),
});

type Rule = { min: number; max: number; integer?: boolean; oneOf?: number[] };

const RULES: { [G in keyof CoordinatorSettings]: Record<keyof CoordinatorSettings[G], Rule> } = {
  handoff: {
    edgeThreshold: { min: 0, max: 0.5 },
    approachFrames: { min: 1, max: 1000, integer: true },
    pauseAfterMisses: { min: 1, max: 100_000, integer: true },
    lostTimeoutMs: { min: 0, max: 3_600_000 },
    recoverWidenMs: { min: 0, max: 3_600_000 },
    neighbourhood: { min: 4, max: 8, oneOf: [4, 8] },
    minActiveCameras: { min: 1, max: 10_000, integer: true },
  },
  fusion: {
    matchRadiusM: { min: 0, max: 100 },
    simultaneityMs: { min: 0, max: 10_000 },
    accelNoiseMps2: { min: 0, max: 1000 },
    dropTrackAfterMs: { min: 0, max: 86_400_000 },
  },
  tracking: {
    offlineTimeoutMs: { min: 1, max: 3_600_000 },
    expectedTargets: { min: 0, max: 100_000, integer: true },
    confirmHits: { min: 1, max: 1000, integer: true },
    tentativeTimeoutMs: { min: 1, max: 600_000 },
    defaultStdM: { min: 1e-6, max: 10 },
    idWaitHits: { min: 0, max: 100_000, integer: true },
    idVoteHalfLifeMs: { min: 1, max: 3_600_000 },
    idConfirmVotes: { min: 0.01, max: 10_000 },
    idLeadRatio: { min: 1, max: 1000 },
    idSwitchRatio: { min: 1, max: 1_000_000 },
  },
};

/** Merge a partial update into `base`; throws an Error naming the bad setting and its allowed range (nothing changes then). */
export function mergeSettings(base: CoordinatorSettings, patch: CoordinatorSettingsPatch | undefined): CoordinatorSettings {
  const out: CoordinatorSettings = { handoff: { ...base.handoff }, fusion: { ...base.fusion }, tracking: { ...base.tracking } };
  if (patch === undefined) return out;
  if (patch === null || typeof patch !== 'object') throw new Error('settings must be an object { handoff?, fusion?, tracking? }');
  for (const [group, values] of Object.entries(patch)) {
    if (values === undefined) continue;
    const rules = RULES[group as keyof CoordinatorSettings] as Record<string, Rule> | undefined;
    if (!rules) throw new Error(`settings.${group} is not a settings group (known: handoff, fusion, tracking)`);
    if (values === null || typeof values !== 'object') throw new Error(`settings.${group} must be an object`);
    for (const [key, value] of Object.entries(values as Record<string, unknown>)) {
      if (value === undefined) continue;
      const rule = rules[key];
      if (!rule) throw new Error(`settings.${group}.${key} is not a setting (known: ${Object.keys(rules).join(', ')})`);
      const range = rule.oneOf
        ? `one of ${rule.oneOf.join(', ')}`
        : `${rule.integer ? 'an integer' : 'a number'} in [${rule.min}, ${rule.max}]`;
      if (
        typeof value !== 'number' ||
        !Number.isFinite(value) ||
        value < rule.min ||
        value > rule.max ||
        (rule.integer && !Number.isInteger(value)) ||
        (rule.oneOf && !rule.oneOf.includes(value))
      )
        throw new Error(`settings.${group}.${key} must be ${range}, got ${JSON.stringify(value)}`);
      (out as unknown as Record<string, Record<string, number>>)[group][key] = value;
    }
  }
  return out;
}
