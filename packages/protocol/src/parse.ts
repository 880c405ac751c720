import type { z } from 'zod';
import type { ErrorCode } from './error-codes.ts';
import { fastParseDetections } from './fast-detections.ts';
import { CameraToHub, ClientToHub, ConsumerToHub, HubToCamera, HubToConsumer } from './messages.ts';
import { checkProtocolVersion, PROTOCOL_VERSION } from './version.ts';

// TextDecoder exists in browsers, workers and Node; declared here because the package has no DOM or Node types.
declare const TextDecoder: new (label?: string, options?: { fatal?: boolean }) => { decode(input: Uint8Array): string };

/** Default per-message size limit, bytes (UTF-8). */
export const DEFAULT_MAX_MESSAGE_BYTES = 1_048_576;

export const DIRECTIONS = {
  cameraToHub: CameraToHub,
  hubToCamera: HubToCamera,
  consumerToHub: ConsumerToHub,
  hubToConsumer: HubToConsumer,
  clientToHub: ClientToHub,
} as const;
export type Direction = keyof typeof DIRECTIONS;
export type MessageOf<D extends Direction> = z.infer<(typeof DIRECTIONS)[D]>;

export type ParseFailure = { ok: false; code: ErrorCode; message: string; ref?: string };
export type ParseResult<T> = { ok: true; message: T } | ParseFailure;

export interface ParseOptions {
  /** Largest accepted message, UTF-8 bytes. Default DEFAULT_MAX_MESSAGE_BYTES (1 MiB). */
  maxBytes?: number;
  /** This side's protocol version, for the `hello` / `welcome` check. Default PROTOCOL_VERSION. */
  protocolVersion?: number;
}

/** Types a client may send; used to answer `forbidden` rather than `unknownType` for a message of another role. */
const CLIENT_TYPES = new Set<string>(ClientToHub.options.map((o) => o.shape.type.value));
const TYPES_BY_DIRECTION = Object.fromEntries(
  Object.entries(DIRECTIONS).map(([d, u]) => [d, new Set<string>(u.options.map((o) => o.shape.type.value))]),
) as Record<Direction, Set<string>>;

/**
 * Checks one frame from the wire: size → UTF-8 → JSON.parse → `type` known in this direction → protocol
 * version (hello / welcome) → schema. Never throws; a failure carries the stable error code to reply with.
 */
export function parseMessage<D extends Direction>(
  direction: D,
  raw: string | ArrayBuffer | Uint8Array,
  options: ParseOptions = {},
): ParseResult<MessageOf<D>> {
  const union = DIRECTIONS[direction];
  if (!union) return { ok: false, code: 'internal', message: `parseMessage: unknown direction ${String(direction)}` };
  const json = decodeJson(raw, options.maxBytes ?? DEFAULT_MAX_MESSAGE_BYTES);
  if (!json.ok) return json;
  const value = json.value;
  if (typeof value !== 'object' || value === null || Array.isArray(value)) {
    return { ok: false, code: 'badMessage', message: 'expected a JSON object with a string "type"' };
  }
  const type = (value as { type?: unknown }).type;
  if (typeof type !== 'string') {
    return { ok: false, code: 'badMessage', message: `type: expected string, received ${describe(type)}` };
  }
  const ref = type.length <= 64 ? type : undefined;
  if (!TYPES_BY_DIRECTION[direction].has(type)) {
    const known = direction.endsWith('ToHub') && CLIENT_TYPES.has(type);
    return known
      ? { ok: false, code: 'forbidden', message: `"${type}" may not be sent on this connection (${direction})`, ref }
      : { ok: false, code: 'unknownType', message: `unknown message type "${ref ?? type.slice(0, 64) + '…'}" (${direction})`, ref };
  }
  if (type === 'hello' || type === 'welcome') {
    const theirs = (value as { protocolVersion?: unknown }).protocolVersion;
    if (typeof theirs === 'number' && Number.isInteger(theirs)) {
      const ours = options.protocolVersion ?? PROTOCOL_VERSION;
      const check = type === 'hello' ? checkProtocolVersion(theirs, ours) : checkProtocolVersion(ours, theirs);
      if (!check.ok) return { ok: false, code: check.code, message: check.message, ref };
    }
  }
  if (type === 'detections') {
    // The hot path (30 Hz per camera): a hand-written check with the schema's limits; Zod only when it declines.
    const fast = fastParseDetections(value);
    if (fast) return { ok: true, message: fast as MessageOf<D> };
  }
  const result = union.safeParse(value);
  if (!result.success) return { ok: false, code: 'badMessage', message: formatIssue(result.error.issues), ref };
  return { ok: true, message: result.data as MessageOf<D> };
}

/** Size check and JSON.parse shared with parseRosbridge. */
export function decodeJson(raw: string | ArrayBuffer | Uint8Array, maxBytes: number): { ok: true; value: unknown } | ParseFailure {
  let text: string;
  try {
    if (typeof raw === 'string') {
      const bytes = raw.length > maxBytes ? raw.length : raw.length * 3 > maxBytes ? utf8ByteLength(raw) : 0;
      if (bytes > maxBytes) return tooLarge(bytes, maxBytes);
      text = raw;
    } else if (raw instanceof Uint8Array || raw instanceof ArrayBuffer) {
      const bytes = raw.byteLength;
      if (bytes > maxBytes) return tooLarge(bytes, maxBytes);
      const view = raw instanceof Uint8Array ? raw : new Uint8Array(raw);
      try {
        text = new TextDecoder('utf-8', { fatal: true }).decode(view);
      } catch {
        return { ok: false, code: 'badJson', message: 'frame is not valid UTF-8' };
      }
    } else {
      return { ok: false, code: 'badJson', message: `expected a text or binary frame, received ${describe(raw)}` };
    }
  } catch (e) {
    return { ok: false, code: 'internal', message: `could not read the frame: ${String(e)}` };
  }
  try {
    return { ok: true, value: JSON.parse(text) };
  } catch (e) {
    const detail = e instanceof Error ? e.message : String(e);
    return { ok: false, code: 'badJson', message: `invalid JSON: ${detail.slice(0, 200)}` };
  }
}

function tooLarge(bytes: number, maxBytes: number): ParseFailure {
  return { ok: false, code: 'tooLarge', message: `message is ${bytes} bytes, the limit is ${maxBytes}` };
}

/** UTF-8 length of a JS string without TextEncoder. */
export function utf8ByteLength(s: string): number {
  let n = 0;
  for (let i = 0; i < s.length; i++) {
    const c = s.charCodeAt(i);
    if (c < 0x80) n += 1;
    else if (c < 0x800) n += 2;
    else if (c >= 0xd800 && c <= 0xdbff && i + 1 < s.length && (s.charCodeAt(i + 1) & 0xfc00) === 0xdc00) {
      n += 4;
      i++;
    } else n += 3;
  }
  return n;
}

type Issue = z.core.$ZodIssue;

/** "targets.0.ellipse.a: expected number, received string" — the path and text of the first (deepest-first-branch) issue. */
export function formatIssue(issues: readonly Issue[], prefix: PropertyKey[] = []): string {
  const issue = issues[0];
  if (!issue) return 'invalid message';
  const path = [...prefix, ...issue.path];
  if (issue.code === 'invalid_union' && issue.errors.length > 0) {
    // Report the branch that got furthest (most path segments); ties → the first branch.
    let best = issue.errors[0];
    for (const branch of issue.errors) if ((branch[0]?.path.length ?? 0) > (best[0]?.path.length ?? 0)) best = branch;
    if (best.length > 0 && best[0].path.length > 0) return formatIssue(best, path);
    const where = path.length ? path.map(String).join('.') : '(root)';
    const options = issue.errors.map((b) => (b[0]?.message ?? 'invalid').replace(/^Invalid input: /, ''));
    return `${where}: ${options.join(' or ')}`;
  }
  const where = path.length ? path.map(String).join('.') : '(root)';
  return `${where}: ${issue.message.replace(/^Invalid input: /, '')}`;
}

function describe(v: unknown): string {
  if (v === null) return 'null';
  if (Array.isArray(v)) return 'array';
  return typeof v;
}
