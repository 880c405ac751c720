import {
  Calibration,
  DEFAULT_DETECTOR_SETTINGS,
  DEFAULT_HUB_SETTINGS,
  DEFAULT_FUSION_SETTINGS,
  DEFAULT_HANDOFF_SETTINGS,
  DeviceId,
  GridConfig,
  HubSettings,
  Pose3,
  SlotId,
  WorldFrame,
  parseSlotId,
  withDefaults,
  type Calibration as CalibrationT,
  type GridConfig as GridConfigT,
  type HubSettings as HubSettingsT,
  type Pose3 as Pose3T,
  type WorldFrame as WorldFrameT,
} from '@roundel/protocol';
import { existsSync } from 'node:fs';
import { idSettingsProblem } from './detector-settings.ts';
import type { Logger } from './log.ts';
import { JsonStore } from './store.ts';
import { TOKEN_PATTERN, randomToken } from './tokens.ts';

/** Everything the hub keeps in its data directory, one JSON file per field (see server/README.md "Data directory"). */
export interface PersistedState {
  grid: GridConfigT;
  /** deviceId → slot. */
  slots: Record<string, string>;
  /** deviceId → "WIDTHxHEIGHT" → calibration uploaded by that phone. */
  calibrations: Record<string, Record<string, CalibrationT>>;
  /** slot → measured camera pose in the world (4-marker or automatic registration); overrides the grid offsets. */
  registrations: Record<string, Pose3T>;
  worldFrame: WorldFrameT;
  settings: HubSettingsT;
  /** deviceId → what the hub last heard about a phone (name, last connection). */
  devices: Record<string, DeviceRecord>;
  tokens: StoredTokens;
}

/** What the hub keeps about one phone. */
export interface DeviceRecord {
  name?: string;
  lastSeenMs?: number;
  /** SHA-256 (hex) of the device secret given in its first welcome; a hello for this deviceId must carry the secret. */
  secretSha256?: string;
}

export interface StoredTokens {
  adminToken: string;
  readToken: string;
  joinSecret: string;
  /** Per slot (or `any`): how often its join token was rotated; 0 / absent = the original token. */
  joinRotations?: Record<string, number>;
}

export const FILES = {
  grid: 'grid.json',
  slots: 'slots.json',
  calibrations: 'calibrations.json',
  registrations: 'registrations.json',
  worldFrame: 'world-frame.json',
  settings: 'settings.json',
  devices: 'devices.json',
  tokens: 'tokens.json',
} as const satisfies Record<keyof PersistedState, string>;

export const DEFAULT_GRID: GridConfigT = { rows: 2, cols: 2, spacingM: [1, 1] };

function record<V>(raw: unknown, what: string, key: (k: string) => void, value: (v: unknown) => V): Record<string, V> {
  if (typeof raw !== 'object' || raw === null || Array.isArray(raw)) throw new Error(`${what}: expected an object`);
  const out: Record<string, V> = {};
  for (const [k, v] of Object.entries(raw)) {
    key(k);
    out[k] = value(v);
  }
  return out;
}

const firstIssue = (e: unknown) => (e instanceof Error ? e.message.slice(0, 300) : String(e));
function parseWith<T>(schema: { parse(v: unknown): T }, v: unknown, where: string): T {
  try {
    return schema.parse(v);
  } catch (e) {
    throw new Error(`${where}: ${firstIssue(e).replace(/\s+/g, ' ')}`);
  }
}

/** Loads every file (a corrupt one is moved aside and replaced by its defaults) and fills tokens on first start. */
export function loadState(store: JsonStore, log: Logger): PersistedState {
  const grid = store.load(
    FILES.grid,
    (v) => parseWith(GridConfig, v, 'grid'),
    () => ({ ...DEFAULT_GRID }),
  );
  const slots = store.load(
    FILES.slots,
    (v) =>
      record(
        v,
        'slots',
        (k) => parseWith(DeviceId, k, 'deviceId'),
        (s) => parseWith(SlotId, s, 'slot'),
      ),
    () => ({}),
  );
  const calibrations = store.load(
    FILES.calibrations,
    (v) =>
      record(
        v,
        'calibrations',
        (k) => parseWith(DeviceId, k, 'deviceId'),
        (per) =>
          record(
            per,
            'calibrations.<device>',
            (k) => {
              if (!/^\d+x\d+$/.test(k)) throw new Error(`resolution key ${k} is not WIDTHxHEIGHT`);
            },
            (c) => parseWith(Calibration, c, 'calibration'),
          ),
      ),
    () => ({}),
  );
  const registrations = store.load(
    FILES.registrations,
    (v) =>
      record(
        v,
        'registrations',
        (k) => parseWith(SlotId, k, 'slot'),
        (p) => parseWith(Pose3, p, 'pose'),
      ),
    () => ({}),
  );
  const worldFrame = store.load(
    FILES.worldFrame,
    (v) => parseWith(WorldFrame, v, 'worldFrame'),
    (): WorldFrameT => ({ source: 'originCamera', originSlot: 'r0c0' }),
  );
  const settings = store.load(
    FILES.settings,
    (v) => {
      const o = (v ?? {}) as Partial<HubSettingsT>;
      if (typeof v !== 'object' || v === null) throw new Error('settings: expected an object');
      // Fields added to the protocol after the file was written take their defaults.
      const parsed = parseWith(
        HubSettings,
        {
          detector: withDefaults(DEFAULT_DETECTOR_SETTINGS, o.detector),
          handoff: withDefaults(DEFAULT_HANDOFF_SETTINGS, o.handoff),
          fusion: withDefaults(DEFAULT_FUSION_SETTINGS, o.fusion),
        },
        'settings',
      );
      const idProblem = idSettingsProblem(parsed.detector);
      if (idProblem) throw new Error(`settings: ${idProblem}`);
      return parsed;
    },
    () => structuredClone(DEFAULT_HUB_SETTINGS),
  );
  const devices = store.load(
    FILES.devices,
    (v) =>
      record(
        v,
        'devices',
        (k) => parseWith(DeviceId, k, 'deviceId'),
        (d) => {
          if (typeof d !== 'object' || d === null) throw new Error('devices.<device>: expected an object');
          const o = d as { name?: unknown; lastSeenMs?: unknown; secretSha256?: unknown };
          const rec: DeviceRecord = {
            name: typeof o.name === 'string' ? o.name.slice(0, 128) : undefined,
            lastSeenMs: typeof o.lastSeenMs === 'number' ? o.lastSeenMs : undefined,
          };
          if (o.secretSha256 !== undefined) {
            if (typeof o.secretSha256 !== 'string' || !/^[0-9a-f]{64}$/.test(o.secretSha256))
              throw new Error('devices.<device>.secretSha256: expected 64 hex digits');
            rec.secretSha256 = o.secretSha256;
          }
          return rec;
        },
      ),
    () => ({}),
  );
  let fresh = false;
  const tokens = store.load(
    FILES.tokens,
    (v) => {
      const o = v as Record<string, unknown>;
      for (const k of ['adminToken', 'readToken', 'joinSecret']) {
        if (typeof o?.[k] !== 'string' || !TOKEN_PATTERN.test(o[k] as string)) throw new Error(`tokens.${k} missing or malformed`);
      }
      const t: StoredTokens = { adminToken: o.adminToken as string, readToken: o.readToken as string, joinSecret: o.joinSecret as string };
      if (o.joinRotations !== undefined) {
        t.joinRotations = record(
          o.joinRotations,
          'tokens.joinRotations',
          (k) => {
            if (k !== 'any') parseWith(SlotId, k, 'slot');
          },
          (n) => {
            if (typeof n !== 'number' || !Number.isInteger(n) || n < 0)
              throw new Error('tokens.joinRotations.<slot>: expected an integer >= 0');
            return n;
          },
        );
      }
      return t;
    },
    () => {
      fresh = true;
      return { adminToken: randomToken(), readToken: randomToken(), joinSecret: randomToken() };
    },
  );
  if (fresh) {
    store.save(FILES.tokens, tokens);
    // A data directory with other state but no tokens lost them: every printed QR code and token changed.
    const hadState = (Object.keys(FILES) as (keyof typeof FILES)[]).some((k) => k !== 'tokens' && existsSync(store.path(FILES[k])));
    if (store.lostToCorruption(FILES.tokens) || hadState) {
      process.stderr.write(
        `[roundel error] ${store.path(FILES.tokens)} ${store.lostToCorruption(FILES.tokens) ? 'and its backup are corrupt' : 'and its backup are missing'}: made NEW tokens. ` +
          "EVERY join QR code printed before is now invalid (print new ones from the dashboard), and the admin token and the robots' read token changed (see below).\n",
      );
    } else log.debug('made new admin and read tokens and a join secret');
  }
  // Slot assignments outlive a lost grid: the default grid grows to hold every slot a phone or a registration had.
  if (store.lostToCorruption(FILES.grid)) {
    let rows = grid.rows,
      cols = grid.cols;
    for (const slot of [...Object.values(slots as Record<string, string>), ...Object.keys(registrations)]) {
      const p = parseSlotId(slot);
      if (p) {
        rows = Math.max(rows, Math.min(32, p.row + 1));
        cols = Math.max(cols, Math.min(32, p.col + 1));
      }
    }
    if (rows !== grid.rows || cols !== grid.cols) {
      grid.rows = rows;
      grid.cols = cols;
      process.stderr.write(
        `[roundel error] the default grid was made ${rows} × ${cols} so that the slot assignments in ${FILES.slots} still fit; set the grid again on the dashboard\n`,
      );
    }
  }
  return { grid, slots, calibrations, registrations, worldFrame, settings, devices, tokens };
}

/**
 * When the state files are written: `save` writes one now (unless it holds that content already), `saveSoon` coalesces
 * frequent, unimportant writes (last-seen times, joins) into one after `delayMs`; `flush` writes what is pending and
 * `stop` (after the hub closed) makes later calls do nothing.
 */
export class Persistence {
  private readonly lastSaved = new Map<string, string>();
  private readonly pending = new Set<keyof typeof FILES>();
  private timer: NodeJS.Timeout | null = null;
  private duePerf = Infinity;
  private stopped = false;

  constructor(
    private readonly store: JsonStore,
    private readonly state: PersistedState,
    private readonly log: Logger,
  ) {}

  get isStopped(): boolean {
    return this.stopped;
  }

  /** Writes one data file now, unless it holds exactly this content already. */
  save(key: keyof typeof FILES): void {
    try {
      const text = JSON.stringify(this.state[key]);
      if (this.lastSaved.get(key) === text) return;
      this.store.save(FILES[key], this.state[key]);
      this.lastSaved.set(key, text);
    } catch (err) {
      this.log.error(`could not save ${FILES[key]}: ${err instanceof Error ? err.message : String(err)}`);
    }
  }

  /** Writes a file within `delayMs` (together with every other file due by then). */
  saveSoon(key: keyof typeof FILES, delayMs = 1000): void {
    if (this.stopped) return;
    this.pending.add(key);
    const due = performance.now() + delayMs;
    if (this.timer && due >= this.duePerf) return;
    if (this.timer) clearTimeout(this.timer);
    this.duePerf = due;
    this.timer = setTimeout(() => this.flush(), delayMs);
  }

  /** Writes every pending file now. */
  flush(): void {
    if (this.timer) clearTimeout(this.timer);
    this.timer = null;
    this.duePerf = Infinity;
    for (const k of this.pending) this.save(k);
    this.pending.clear();
  }

  /** Writes what is pending, then nothing more is scheduled. */
  stop(): void {
    this.flush();
    this.stopped = true;
  }
}
