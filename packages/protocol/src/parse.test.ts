import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import {
  checkProtocolVersion,
  DEFAULT_DETECTOR_SETTINGS,
  DEFAULT_HANDOFF_SETTINGS,
  DEFAULT_MAX_MESSAGE_BYTES,
  DetectorSettings,
  DetectorSettingsPatch,
  errorMessage,
  GridConfig,
  gridSlotIds,
  HandoffSettings,
  isAdminMessage,
  MESSAGE_SCHEMAS,
  parseMessage,
  parseSlotId,
  PROTOCOL_VERSION,
  slotId,
  slotOffsetM,
  utf8ByteLength,
  withDefaults,
  type Detections,
} from './index.ts';

const spec = readFileSync(new URL('../SPEC.md', import.meta.url), 'utf8');
const specMessages: Record<string, unknown>[] = [...spec.matchAll(/^```json\n([\s\S]*?)^```$/gm)]
  .map((m) => JSON.parse(m[1]))
  .filter((v) => v && typeof v === 'object' && typeof v.type === 'string' && v.type in MESSAGE_SCHEMAS);

const detections: Detections = {
  type: 'detections',
  frameId: 7,
  captureTimeMs: 1000.5,
  frameWidth: 640,
  frameHeight: 480,
  processingMs: 3.2,
  targets: [
    {
      ellipse: { cx: 320, cy: 240, a: 30, b: 28, angle: 0.1 },
      u: 320.2,
      v: 240.1,
      positionCam: [0, 0, 1.5],
      normalCam: [0, 0, -1],
      stdM: [0.001, 0.001, 0.003],
      edgeDistances: { left: 290, right: 290, top: 212, bottom: 212 },
      score: 0.9,
    },
  ],
};

function directionOf(type: string) {
  if (['detections', 'status', 'calibration', 'deviceReport'].includes(type)) return 'cameraToHub' as const;
  if (
    [
      'hello',
      'ping',
      'subscribe',
      'setGrid',
      'moveCamera',
      'setSettings',
      'setWorldFrame',
      'recording',
      'startRegistration',
      'acceptRegistration',
      'cancelRegistration',
      'rotateJoinToken',
      'rotateReadToken',
    ].includes(type)
  )
    return 'clientToHub' as const;
  if (['pause', 'resume', 'settings', 'slotAssigned'].includes(type)) return 'hubToCamera' as const;
  return 'hubToConsumer' as const;
}

/** Every leaf of a JSON value with its dotted path. */
function leaves(v: unknown, path: string[] = []): { path: string[]; value: unknown }[] {
  if (Array.isArray(v)) return v.flatMap((x, i) => leaves(x, [...path, String(i)]));
  if (v && typeof v === 'object') return Object.entries(v).flatMap(([k, x]) => leaves(x, [...path, k]));
  return [{ path, value: v }];
}

function setPath(root: unknown, path: string[], value: unknown): unknown {
  const copy = structuredClone(root) as Record<string, unknown>;
  let node: Record<string, unknown> = copy;
  for (const key of path.slice(0, -1)) node = node[key] as Record<string, unknown>;
  node[path[path.length - 1]] = value;
  return copy;
}

describe('parseMessage', () => {
  it('accepts a valid detections message and returns the typed value', () => {
    const r = parseMessage('cameraToHub', JSON.stringify(detections));
    expect(r).toEqual({ ok: true, message: detections });
  });

  it('accepts Uint8Array and ArrayBuffer frames holding UTF-8 JSON', () => {
    const bytes = new TextEncoder().encode(JSON.stringify(detections));
    expect(parseMessage('cameraToHub', bytes).ok).toBe(true);
    expect(parseMessage('cameraToHub', bytes.buffer.slice(0, bytes.byteLength)).ok).toBe(true);
  });

  it('a wrong type in any field of any SPEC example → badMessage naming the path', () => {
    expect(specMessages.length).toBeGreaterThan(20);
    let cases = 0;
    for (const msg of specMessages) {
      const direction = directionOf(msg.type as string);
      for (const leaf of leaves(msg)) {
        const wrong = typeof leaf.value === 'string' ? 5 : leaf.value === null ? true : 'x';
        const r = parseMessage(direction, JSON.stringify(setPath(msg, leaf.path, wrong)));
        const where = leaf.path.join('.');
        expect(r.ok, `${msg.type} ${where}`).toBe(false);
        if (r.ok) continue;
        expect(r.code, `${msg.type} ${where}: ${r.message}`).toBe('badMessage');
        expect(r.message.startsWith(`${where}: `), `${msg.type} ${where} → ${r.message}`).toBe(true);
        cases++;
      }
    }
    expect(cases).toBeGreaterThan(250);
  });

  it('names nested paths and the expected type', () => {
    const bad = setPath(detections, ['targets', '0', 'ellipse', 'a'], 'wide');
    expect(parseMessage('cameraToHub', JSON.stringify(bad))).toEqual({
      ok: false,
      code: 'badMessage',
      message: 'targets.0.ellipse.a: expected number, received string',
      ref: 'detections',
    });
  });

  it('reports missing fields and out-of-range values with their path', () => {
    const { frameWidth: _, ...missing } = detections;
    const r1 = parseMessage('cameraToHub', JSON.stringify(missing));
    expect(r1).toMatchObject({ ok: false, code: 'badMessage', message: 'frameWidth: expected number, received undefined' });
    const r2 = parseMessage('cameraToHub', JSON.stringify(setPath(detections, ['targets', '0', 'score'], 1.5)));
    expect(r2).toMatchObject({ ok: false, code: 'badMessage' });
    expect(!r2.ok && r2.message).toMatch(/^targets\.0\.score: Too big/);
    const r3 = parseMessage('cameraToHub', JSON.stringify(setPath(detections, ['targets', '0', 'ellipse', 'b'], 31)));
    expect(!r3.ok && r3.message).toBe('targets.0.ellipse.b: expected b <= a');
  });

  it('too many targets → badMessage; oversized frames → tooLarge before parsing', () => {
    const many = { ...detections, targets: Array.from({ length: 1001 }, () => detections.targets[0]) };
    expect(parseMessage('cameraToHub', JSON.stringify(many))).toMatchObject({ code: 'badMessage' });
    const text = JSON.stringify(detections);
    expect(parseMessage('cameraToHub', text, { maxBytes: text.length - 1 })).toMatchObject({ ok: false, code: 'tooLarge' });
    expect(parseMessage('cameraToHub', text, { maxBytes: text.length }).ok).toBe(true);
    expect(parseMessage('cameraToHub', 'x'.repeat(DEFAULT_MAX_MESSAGE_BYTES + 1))).toMatchObject({ code: 'tooLarge' });
    expect(parseMessage('cameraToHub', new Uint8Array(101), { maxBytes: 100 })).toMatchObject({ code: 'tooLarge' });
    // Multi-byte characters count as UTF-8 bytes, not UTF-16 units.
    const wide = JSON.stringify({ type: 'ping', clientTimeMs: 1, note: 'é'.repeat(40) });
    expect(utf8ByteLength(wide)).toBe(wide.length + 40);
    expect(parseMessage('cameraToHub', wide, { maxBytes: wide.length + 39 })).toMatchObject({ code: 'tooLarge' });
    expect(parseMessage('cameraToHub', wide, { maxBytes: wide.length + 40 }).ok).toBe(true);
    expect(utf8ByteLength('😀')).toBe(4);
  });

  it('garbage → badJson, never throws', () => {
    const garbage: (string | Uint8Array)[] = [
      '',
      '{',
      '{"type":',
      'nul',
      '\u0000\u0001',
      new Uint8Array([0xff, 0xfe, 0xfd]),
      new Uint8Array([0x7b, 0xc3]),
    ];
    for (const g of garbage) expect(parseMessage('consumerToHub', g)).toMatchObject({ ok: false, code: 'badJson' });
    let seed = 12345;
    for (let i = 0; i < 2000; i++) {
      const bytes = new Uint8Array(1 + (i % 64));
      for (let j = 0; j < bytes.length; j++) bytes[j] = (seed = (seed * 1103515245 + 12345) >>> 0) >>> 24;
      const r = parseMessage('cameraToHub', bytes);
      expect(r.ok).toBe(false);
    }
    expect(parseMessage('cameraToHub', 42 as unknown as string)).toMatchObject({ ok: false, code: 'badJson' });
  });

  it('JSON that is not an object with a string type → badMessage', () => {
    for (const raw of ['42', '"hello"', 'null', '[]', '{}', '{"type":7}']) {
      expect(parseMessage('hubToConsumer', raw)).toMatchObject({ ok: false, code: 'badMessage' });
    }
    expect(parseMessage('hubToConsumer', '{"type":7}')).toMatchObject({ message: 'type: expected string, received number' });
  });

  it("unknown type → unknownType; another role's message → forbidden", () => {
    expect(parseMessage('cameraToHub', '{"type":"teleport"}')).toMatchObject({ ok: false, code: 'unknownType', ref: 'teleport' });
    expect(parseMessage('hubToCamera', '{"type":"poses","timeMs":1,"targets":[]}')).toMatchObject({ code: 'unknownType' });
    expect(parseMessage('cameraToHub', '{"type":"subscribe","targets":"all"}')).toMatchObject({ code: 'forbidden', ref: 'subscribe' });
    expect(parseMessage('consumerToHub', JSON.stringify(detections))).toMatchObject({ code: 'forbidden', ref: 'detections' });
    const long = parseMessage('cameraToHub', JSON.stringify({ type: 'x'.repeat(5000) }));
    expect(long).toMatchObject({ code: 'unknownType' });
    expect(!long.ok && long.message.length).toBeLessThan(200);
  });

  it('checks protocolVersion in hello and welcome before the rest of the schema', () => {
    const hello = { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot', token: 'r' };
    expect(parseMessage('consumerToHub', JSON.stringify(hello)).ok).toBe(true);
    expect(
      parseMessage('consumerToHub', JSON.stringify({ ...hello, protocolVersion: PROTOCOL_VERSION - 1, role: 'nonsense' })),
    ).toMatchObject({ ok: false, code: 'clientTooOld' });
    expect(parseMessage('consumerToHub', JSON.stringify({ ...hello, protocolVersion: PROTOCOL_VERSION + 1 }))).toMatchObject({
      ok: false,
      code: 'serverTooOld',
    });
    const welcome = { type: 'welcome', protocolVersion: PROTOCOL_VERSION + 1, role: 'robot', sessionId: 's', serverTimeMs: 0 };
    expect(parseMessage('hubToConsumer', JSON.stringify(welcome))).toMatchObject({ code: 'clientTooOld' });
    expect(parseMessage('hubToConsumer', JSON.stringify({ ...welcome, protocolVersion: PROTOCOL_VERSION - 1 }))).toMatchObject({
      code: 'serverTooOld',
    });
    // A client built for version 2 talking to this hub: the option overrides this side's version.
    expect(parseMessage('consumerToHub', JSON.stringify(hello), { protocolVersion: 2 })).toMatchObject({ code: 'clientTooOld' });
  });
});

describe('checkProtocolVersion', () => {
  it('names which side is too old', () => {
    expect(checkProtocolVersion(1, 1)).toEqual({ ok: true });
    expect(checkProtocolVersion(1, 2)).toMatchObject({ ok: false, code: 'clientTooOld' });
    expect(checkProtocolVersion(3, 2)).toMatchObject({ ok: false, code: 'serverTooOld' });
    expect(checkProtocolVersion(PROTOCOL_VERSION)).toEqual({ ok: true });
  });
});

describe('values', () => {
  it('settings defaults are valid and patches carry no defaults', () => {
    expect(HandoffSettings.parse(DEFAULT_HANDOFF_SETTINGS)).toEqual(DEFAULT_HANDOFF_SETTINGS);
    expect(DetectorSettings.parse(DEFAULT_DETECTOR_SETTINGS)).toEqual(DEFAULT_DETECTOR_SETTINGS);
    expect(DEFAULT_HANDOFF_SETTINGS.edgeThreshold).toBe(0.15);
    expect(DEFAULT_HANDOFF_SETTINGS.approachFrames).toBe(3);
    expect(DEFAULT_HANDOFF_SETTINGS.pauseAfterMisses).toBe(15);
    expect(DEFAULT_DETECTOR_SETTINGS.outerDiameterM).toBe(0.122);
    expect(DEFAULT_DETECTOR_SETTINGS.innerDiameterM).toBe(0.05);
    expect(DetectorSettingsPatch.parse({ maxFps: 10 })).toEqual({ maxFps: 10 });
    expect(withDefaults(DEFAULT_HANDOFF_SETTINGS, { edgeThreshold: 0.3 })).toEqual({ ...DEFAULT_HANDOFF_SETTINGS, edgeThreshold: 0.3 });
    expect(HandoffSettings.safeParse({ ...DEFAULT_HANDOFF_SETTINGS, edgeThreshold: 0.6 }).success).toBe(false);
    expect(DetectorSettings.safeParse({ ...DEFAULT_DETECTOR_SETTINGS, innerDiameterM: 0.2 }).success).toBe(false);
  });

  it('grid needs spacing or offsets inside rows × cols', () => {
    expect(GridConfig.safeParse({ rows: 1, cols: 2, spacingM: [1, 1] }).success).toBe(true);
    expect(GridConfig.safeParse({ rows: 1, cols: 2 }).success).toBe(false);
    expect(GridConfig.safeParse({ rows: 1, cols: 2, offsetsM: { r0c2: [0, 0] } }).success).toBe(false);
    expect(GridConfig.safeParse({ rows: 1, cols: 2, offsetsM: { x1: [0, 0] } }).success).toBe(false);
  });

  it('slot ids round-trip and bad arguments throw a clear error', () => {
    expect(slotId(0, 1)).toBe('r0c1');
    expect(parseSlotId('r12c3')).toEqual({ row: 12, col: 3 });
    expect(parseSlotId('r1')).toBeNull();
    expect(() => slotId(-1, 0)).toThrow(/row must be an integer 0..99/);
  });

  it('slot offsets follow x along columns and y along −rows, or explicit offsets', () => {
    const grid = { rows: 2, cols: 2, spacingM: [1.5, 1] as [number, number] };
    expect(gridSlotIds(grid)).toEqual(['r0c0', 'r0c1', 'r1c0', 'r1c1']);
    expect(slotOffsetM(grid, 'r1c1')).toEqual([1.5, -1]);
    expect(slotOffsetM({ ...grid, offsetsM: { r1c1: [2, -3] } }, 'r1c1')).toEqual([2, -3]);
  });

  it('admin messages and error builder', () => {
    expect(isAdminMessage({ type: 'setGrid' })).toBe(true);
    expect(isAdminMessage({ type: 'subscribe' })).toBe(false);
    expect(errorMessage('rateLimited', 'slow down', 'detections')).toEqual({
      type: 'error',
      code: 'rateLimited',
      message: 'slow down',
      ref: 'detections',
    });
    expect(parseMessage('hubToCamera', JSON.stringify(errorMessage('internal', 'x'))).ok).toBe(true);
  });
});

describe('computeEdgeDistances', () => {
  it('measures from the ellipse extent to the frame edges in px', async () => {
    const { computeEdgeDistances } = await import('./index.ts');
    expect(computeEdgeDistances({ cx: 100, cy: 50, a: 20, b: 10, angle: 0 }, 640, 480)).toEqual({
      left: 80.5,
      right: 519.5,
      top: 40.5,
      bottom: 419.5,
    });
    const r = computeEdgeDistances({ cx: 100, cy: 50, a: 20, b: 10, angle: Math.PI / 2 }, 640, 480);
    expect(r.left).toBeCloseTo(90.5, 9);
    expect(r.top).toBeCloseTo(30.5, 9);
    expect(computeEdgeDistances({ cx: 5, cy: 240, a: 20, b: 20, angle: 0 }, 640, 480).left).toBe(-14.5);
  });
});
