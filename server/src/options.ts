import { resolve } from 'node:path';
import { DEFAULT_PLAUSIBILITY, type PlausibilityLimits } from '@roundel/protocol';
import { LOG_LEVELS, type LogLevel, type Logger } from './log.ts';
import { TOKEN_PATTERN } from './tokens.ts';

/** Options of `createHub`; the CLI (`main.ts`) fills them from flags and environment variables. */
export interface HubOptions {
  /** TCP port, 0–65535 (0 = any free port). Default 8443. */
  port?: number;
  /** Interface address to listen on. Default 0.0.0.0 (all IPv4 interfaces). */
  host?: string;
  /** Data directory (grid, slots, calibrations, tokens, certificates). Default `.data` under the current directory. */
  dataDir?: string;
  /** Admin token (dashboard, and any role). Default: random on first start, kept in `<data>/tokens.json`. */
  adminToken?: string;
  /** Read token for robots and ROS clients. Default: random on first start, kept in `<data>/tokens.json`. */
  readToken?: string;
  /** PEM certificate and key to use instead of the hub's own CA-signed one; give both or neither. */
  certFile?: string;
  keyFile?: string;
  /** false = plain HTTP/WS (tests, or behind a TLS proxy). Default true. */
  tls?: boolean;
  logLevel?: LogLevel;
  /** Replaces the stderr logger (tests). */
  logger?: Logger;
  /** Largest inbound WebSocket message answered normally; bigger ones get `tooLarge`. Default 262144 (256 KiB). */
  maxMessageBytes?: number;
  /** Sustained messages per second a camera may send; default 120. */
  cameraRatePerS?: number;
  /** Sustained messages per second a dashboard or robot may send; default 20. */
  consumerRatePerS?: number;
  /** A socket that has not sent a valid `hello` by then is closed. Default 5000 ms. */
  helloTimeoutMs?: number;
  /** Pose messages to a consumer whose send buffer holds more than this are dropped. Default 1048576 (1 MiB). */
  maxBufferedBytes?: number;
  /** Folders served over HTTP; defaults are the repository's apps/camera/dist, apps/dashboard/dist and public/. */
  staticDirs?: { camera?: string; dashboard?: string; public?: string };
  /** Clock in ms (tests). Default Date.now. */
  now?: () => number;
  /** Milliseconds of the hub's time one camera's messages may take per second before its frames are dropped. Default 100. */
  cameraBudgetMsPerS?: number;
  /** Nearest and farthest plausible marker distance from a camera (positionCam), m. Default 0.05 and 50. */
  minRangeM?: number;
  maxRangeM?: number;
  /** Every other plausibility limit of camera frames (see DEFAULT_PLAUSIBILITY in @roundel/protocol). */
  plausibility?: Partial<PlausibilityLimits>;
}

export type ResolvedHubOptions = Required<
  Omit<HubOptions, 'adminToken' | 'readToken' | 'certFile' | 'keyFile' | 'logger' | 'staticDirs' | 'plausibility'>
> & { plausibility: PlausibilityLimits } & Pick<HubOptions, 'adminToken' | 'readToken' | 'certFile' | 'keyFile' | 'logger'> & {
    staticDirs: { camera: string; dashboard: string; public: string };
  };

export const DEFAULTS = {
  port: 8443,
  host: '0.0.0.0',
  dataDir: '.data',
  tls: true,
  logLevel: 'info' as LogLevel,
  maxMessageBytes: 256 * 1024,
  cameraRatePerS: 120,
  consumerRatePerS: 20,
  helloTimeoutMs: 5000,
  maxBufferedBytes: 1024 * 1024,
  cameraBudgetMsPerS: 100,
  minRangeM: DEFAULT_PLAUSIBILITY.minRangeM,
  maxRangeM: DEFAULT_PLAUSIBILITY.maxRangeM,
};

const repoRoot = resolve(new URL('../..', import.meta.url).pathname);

function intIn(name: string, v: unknown, min: number, max: number): number {
  if (typeof v !== 'number' || !Number.isInteger(v) || v < min || v > max) {
    throw new Error(`${name} must be an integer from ${min} to ${max}, got ${JSON.stringify(v)}`);
  }
  return v;
}

function numIn(name: string, v: unknown, min: number, max: number): number {
  if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max)
    throw new Error(`${name} must be a number from ${min} to ${max}, got ${JSON.stringify(v)}`);
  return v;
}

/** Fills defaults and checks every option; a wrong one throws a sentence naming it and the allowed range. */
export function resolveHubOptions(o: HubOptions = {}): ResolvedHubOptions {
  const token = (name: string, v: string | undefined) => {
    if (v !== undefined && (typeof v !== 'string' || !TOKEN_PATTERN.test(v))) {
      throw new Error(
        `${name} must be 16–256 characters from A–Z a–z 0–9 . _ ~ -, got ${typeof v === 'string' ? `${v.length} characters` : typeof v}`,
      );
    }
    return v;
  };
  if ((o.certFile === undefined) !== (o.keyFile === undefined)) {
    throw new Error('cert and key must be given together (--cert FILE --key FILE), got only ' + (o.certFile ? 'cert' : 'key'));
  }
  const logLevel = o.logLevel ?? DEFAULTS.logLevel;
  if (!LOG_LEVELS.includes(logLevel)) throw new Error(`logLevel must be one of ${LOG_LEVELS.join(', ')}, got ${JSON.stringify(logLevel)}`);
  const host = o.host ?? DEFAULTS.host;
  if (typeof host !== 'string' || host.length === 0)
    throw new Error(`host must be an interface address such as 0.0.0.0 or 127.0.0.1, got ${JSON.stringify(host)}`);
  if (o.tls !== undefined && typeof o.tls !== 'boolean') throw new Error(`tls must be true or false, got ${JSON.stringify(o.tls)}`);
  const minRangeM = numIn('minRangeM', o.minRangeM ?? o.plausibility?.minRangeM ?? DEFAULTS.minRangeM, 0.001, 1000);
  const maxRangeM = numIn('maxRangeM', o.maxRangeM ?? o.plausibility?.maxRangeM ?? DEFAULTS.maxRangeM, 0.01, 100_000);
  if (minRangeM >= maxRangeM) throw new Error(`minRangeM must be less than maxRangeM, got ${minRangeM} and ${maxRangeM}`);
  const plausibility: PlausibilityLimits = { ...DEFAULT_PLAUSIBILITY, ...o.plausibility, minRangeM, maxRangeM };
  for (const [k, v] of Object.entries(plausibility)) {
    if (typeof v !== 'number' || !Number.isFinite(v) || v < 0)
      throw new Error(`plausibility.${k} must be a finite number >= 0, got ${JSON.stringify(v)}`);
  }
  return {
    cameraBudgetMsPerS: intIn('cameraBudgetMsPerS', o.cameraBudgetMsPerS ?? DEFAULTS.cameraBudgetMsPerS, 1, 1000),
    minRangeM,
    maxRangeM,
    plausibility,
    port: intIn('port', o.port ?? DEFAULTS.port, 0, 65535),
    host,
    dataDir: resolve(o.dataDir ?? DEFAULTS.dataDir),
    adminToken: token('adminToken', o.adminToken),
    readToken: token('readToken', o.readToken),
    certFile: o.certFile,
    keyFile: o.keyFile,
    tls: o.tls ?? DEFAULTS.tls,
    logLevel,
    logger: o.logger,
    maxMessageBytes: intIn('maxMessageBytes', o.maxMessageBytes ?? DEFAULTS.maxMessageBytes, 1024, 64 * 1024 * 1024),
    cameraRatePerS: intIn('cameraRatePerS', o.cameraRatePerS ?? DEFAULTS.cameraRatePerS, 1, 10_000_000),
    consumerRatePerS: intIn('consumerRatePerS', o.consumerRatePerS ?? DEFAULTS.consumerRatePerS, 1, 10_000_000),
    helloTimeoutMs: intIn('helloTimeoutMs', o.helloTimeoutMs ?? DEFAULTS.helloTimeoutMs, 100, 600_000),
    maxBufferedBytes: intIn('maxBufferedBytes', o.maxBufferedBytes ?? DEFAULTS.maxBufferedBytes, 1024, 1024 * 1024 * 1024),
    staticDirs: {
      camera: o.staticDirs?.camera ?? resolve(repoRoot, 'apps/camera/dist'),
      dashboard: o.staticDirs?.dashboard ?? resolve(repoRoot, 'apps/dashboard/dist'),
      public: o.staticDirs?.public ?? resolve(repoRoot, 'public'),
    },
    now: o.now ?? Date.now,
  };
}

/** One CLI flag: its option name, environment variable, kind and help text (the README table lists the same). */
interface Flag {
  flag: string;
  env: string;
  key: keyof HubOptions | 'qr' | 'help';
  kind: 'int' | 'number' | 'string' | 'bool' | 'negbool';
  help: string;
}

export const FLAGS: Flag[] = [
  { flag: '--port', env: 'ROUNDEL_PORT', key: 'port', kind: 'int', help: 'HTTPS port, 0–65535 (default 8443)' },
  { flag: '--host', env: 'ROUNDEL_HOST', key: 'host', kind: 'string', help: 'interface address (default 0.0.0.0)' },
  { flag: '--data', env: 'ROUNDEL_DATA', key: 'dataDir', kind: 'string', help: 'data directory (default ./.data)' },
  {
    flag: '--admin-token',
    env: 'ROUNDEL_ADMIN_TOKEN',
    key: 'adminToken',
    kind: 'string',
    help: 'admin token (default: random, kept in the data dir)',
  },
  {
    flag: '--read-token',
    env: 'ROUNDEL_READ_TOKEN',
    key: 'readToken',
    kind: 'string',
    help: 'read token for robots (default: random, kept)',
  },
  { flag: '--cert', env: 'ROUNDEL_CERT', key: 'certFile', kind: 'string', help: 'PEM certificate to use instead of the local CA' },
  { flag: '--key', env: 'ROUNDEL_KEY', key: 'keyFile', kind: 'string', help: 'PEM private key for --cert' },
  { flag: '--no-qr', env: 'ROUNDEL_NO_QR', key: 'qr', kind: 'negbool', help: 'do not print the QR code' },
  {
    flag: '--log-level',
    env: 'ROUNDEL_LOG_LEVEL',
    key: 'logLevel',
    kind: 'string',
    help: 'silent, error, warn, info or debug (default info)',
  },
  {
    flag: '--max-message-bytes',
    env: 'ROUNDEL_MAX_MESSAGE_BYTES',
    key: 'maxMessageBytes',
    kind: 'int',
    help: 'largest inbound message, 1024–67108864 (default 262144)',
  },
  { flag: '--camera-rate', env: 'ROUNDEL_CAMERA_RATE', key: 'cameraRatePerS', kind: 'int', help: 'messages/s per camera (default 120)' },
  {
    flag: '--consumer-rate',
    env: 'ROUNDEL_CONSUMER_RATE',
    key: 'consumerRatePerS',
    kind: 'int',
    help: 'messages/s per dashboard or robot (default 20)',
  },
  {
    flag: '--camera-budget-ms',
    env: 'ROUNDEL_CAMERA_BUDGET_MS',
    key: 'cameraBudgetMsPerS',
    kind: 'int',
    help: 'hub time (ms) one camera may take per second, 1–1000 (default 100)',
  },
  {
    flag: '--min-range',
    env: 'ROUNDEL_MIN_RANGE',
    key: 'minRangeM',
    kind: 'number',
    help: 'nearest plausible marker distance from a camera, m (default 0.05)',
  },
  {
    flag: '--max-range',
    env: 'ROUNDEL_MAX_RANGE',
    key: 'maxRangeM',
    kind: 'number',
    help: 'farthest plausible marker distance from a camera, m (default 50)',
  },
  { flag: '--help', env: '', key: 'help', kind: 'bool', help: 'print this help' },
];

export interface CliOptions {
  hub: HubOptions;
  qr: boolean;
  help: boolean;
}

/** Parses argv (without node and script) and the environment; flags win over environment variables. */
export function parseCli(argv: string[], env: NodeJS.ProcessEnv = process.env): CliOptions {
  const values: Record<string, unknown> = {};
  const set = (f: Flag, raw: string | boolean, from: string) => {
    if (f.kind === 'bool' || f.kind === 'negbool') {
      const on = raw === true || raw === '1' || raw === 'true' || raw === 'yes';
      if (typeof raw === 'string' && !['1', '0', 'true', 'false', 'yes', 'no', ''].includes(raw)) {
        throw new Error(`${from} must be 1 or 0, got ${JSON.stringify(raw)}`);
      }
      values[f.key] = f.kind === 'negbool' ? !on : on;
      return;
    }
    if (typeof raw !== 'string') throw new Error(`${from} needs a value`);
    if (f.kind === 'int') {
      if (!/^-?\d+$/.test(raw.trim())) throw new Error(`${from} must be an integer, got ${JSON.stringify(raw)}`);
      values[f.key] = Number(raw);
    } else if (f.kind === 'number') {
      if (!/^-?(\d+\.?\d*|\.\d+)(e-?\d+)?$/i.test(raw.trim())) throw new Error(`${from} must be a number, got ${JSON.stringify(raw)}`);
      values[f.key] = Number(raw);
    } else values[f.key] = raw;
  };
  for (const f of FLAGS) {
    if (f.env && env[f.env] !== undefined && env[f.env] !== '') set(f, env[f.env] as string, f.env);
  }
  for (let i = 0; i < argv.length; i++) {
    const arg = argv[i];
    const eq = arg.indexOf('=');
    const name = eq > 0 ? arg.slice(0, eq) : arg;
    const f = FLAGS.find((x) => x.flag === name);
    if (!f) throw new Error(`unknown option ${JSON.stringify(name)}; the options are ${FLAGS.map((x) => x.flag).join(', ')}`);
    if (f.kind === 'bool' || f.kind === 'negbool') {
      if (eq > 0) throw new Error(`${name} takes no value`);
      set(f, true, name);
    } else {
      const v = eq > 0 ? arg.slice(eq + 1) : argv[++i];
      if (v === undefined || (eq < 0 && v.startsWith('--'))) throw new Error(`${name} needs a value (${f.help})`);
      set(f, v, name);
    }
  }
  const { qr = true, help = false, ...hub } = values as HubOptions & { qr?: boolean; help?: boolean };
  const mapped: HubOptions = { ...hub };
  // Map the CLI flag names onto createHub option names and keep the CLI flag in the error text.
  try {
    resolveHubOptions(mapped);
  } catch (err) {
    const msg = (err as Error).message;
    const f = FLAGS.find((x) => msg.startsWith(x.key + ' ') || msg.startsWith(x.key + ' must'));
    throw new Error(f ? `${f.flag} (${f.env}) ${msg.slice(f.key.length + 1)}` : msg.replace(/^cert and key/, '--cert and --key'));
  }
  return { hub: mapped, qr, help };
}

export function helpText(): string {
  const rows = FLAGS.map(
    (f) =>
      `  ${(f.flag + (f.kind === 'int' || f.kind === 'number' || f.kind === 'string' ? ' VALUE' : '')).padEnd(26)} ${f.help}${f.env ? `  [${f.env}]` : ''}`,
  );
  return ['Usage: npm start -- [options]', '', 'Starts the Roundel hub (HTTPS + WebSocket on one port).', '', ...rows, ''].join('\n');
}
