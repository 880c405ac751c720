// The stock Foxglove WebSocket client (@foxglove/ws-protocol's FoxgloveClient, what Foxglove's app speaks) against the
// real hub's /foxglove endpoint: channels advertised, subscriptions, every message decoded with its channel's schema
// (JSON Schema via ajv, ros2msg via @foxglove/rosmsg + @foxglove/rosmsg2-serialization), at the hub's pose rate.
import { FoxgloveClient, type Channel } from '@foxglove/ws-protocol';
import { parse } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';
import { Ajv2020 } from 'ajv/dist/2020.js';
import WebSocket from 'ws';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { TestClient, connectCamera, connectDashboard, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

const ajv = new Ajv2020({ strict: false, allErrors: true, formats: { 'date-time': (x: string) => !Number.isNaN(Date.parse(x)) } });

function openFoxglove(hub: TestHub, query: string): Promise<{ client: FoxgloveClient; ws: WebSocket }> {
  const ws = new WebSocket(`${hub.foxgloveUrl}${query}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], hub.caCert ? { ca: hub.caCert } : {});
  const client = new FoxgloveClient({ ws: ws as unknown as ConstructorParameters<typeof FoxgloveClient>[0]['ws'] });
  return new Promise((resolve, reject) => {
    client.on('open', () => resolve({ client, ws }));
    ws.on('unexpected-response', (_req, res) => reject(new Error(`HTTP ${res.statusCode}`)));
    ws.on('error', reject);
  });
}

interface Decoded {
  topic: string;
  timestampNs: bigint;
  value: Record<string, unknown>;
}

describe('Foxglove WebSocket endpoint with the stock ws-protocol client', () => {
  let hub: TestHub;
  beforeAll(async () => {
    hub = await startHub();
  });
  afterAll(async () => {
    await hub?.dispose();
  });

  it('refuses a connection without the read token (HTTP 401)', async () => {
    await expect(openFoxglove(hub, '')).rejects.toThrow('HTTP 401');
    await expect(openFoxglove(hub, '?token=not-the-token-not-the-token')).rejects.toThrow('HTTP 401');
  });

  it('advertises every channel; subscribed messages decode with their schemas at the pose rate', async () => {
    const { client, ws } = await openFoxglove(hub, `?token=${hub.readToken}`);
    const channels = new Map<number, Channel>();
    const subs = new Map<number, Channel>();
    const decoded: Decoded[] = [];
    const invalid: string[] = [];
    const times: bigint[] = [];
    const validators = new Map<number, (v: unknown) => boolean>();
    const readers = new Map<number, MessageReader>();
    let serverInfo: { name: string; capabilities: string[] } | null = null;
    client.on('serverInfo', (i) => (serverInfo = i));
    client.on('time', (t) => times.push(t.timestamp));
    const subscribe = (c: Channel) => {
      if (c.schemaEncoding === 'ros2msg') readers.set(c.id, new MessageReader(parse(c.schema, { ros2: true })));
      else validators.set(c.id, ajv.compile(JSON.parse(c.schema)));
      subs.set(client.subscribe(c.id), c);
    };
    client.on('advertise', (list) => {
      for (const c of list) {
        channels.set(c.id, c);
        subscribe(c);
      }
    });
    client.on('message', ({ subscriptionId, timestamp, data }) => {
      const c = subs.get(subscriptionId)!;
      const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
      if (c.encoding === 'cdr') {
        decoded.push({ topic: c.topic, timestampNs: timestamp, value: readers.get(c.id)!.readMessage(bytes) });
        return;
      }
      const value = JSON.parse(new TextDecoder().decode(bytes));
      const validate = validators.get(c.id)! as ((v: unknown) => boolean) & { errors?: unknown };
      if (!validate(value)) invalid.push(`${c.topic}: ${JSON.stringify(validate.errors).slice(0, 300)}`);
      decoded.push({ topic: c.topic, timestampNs: timestamp, value });
    });
    await sleep(300);
    expect(serverInfo).toMatchObject({ name: 'Roundel hub', capabilities: ['time'] });
    expect([...channels.values()].map((c) => `${c.topic} ${c.schemaName}`).sort()).toEqual([
      '/roundel/cameras roundel.Cameras',
      '/roundel/events roundel.HandoffEvent',
      '/roundel/poses roundel.Poses',
      '/roundel/scene foxglove.SceneUpdate',
      '/roundel/targets foxglove.PosesInFrame',
      '/tf foxglove.FrameTransforms',
    ]);

    // A camera joins (an event) and sees one target at 50 Hz; a robot on the native protocol measures the hub's pose rate.
    const d = await connectDashboard(hub);
    const slot = ((await d.next('config')).slots as { slot: string; worldFromCamera: { R: number[]; t: number[] } }[]).find(
      (s) => s.slot === 'r0c0',
    )!.worldFromCamera;
    d.close();
    const robot = await TestClient.open(hub.wsUrl, hub);
    robot.send({ type: 'hello', protocolVersion: 1, role: 'robot', token: hub.readToken });
    const cam = await connectCamera(hub, 'fox-phone', 'r0c0');
    const positionCam: [number, number, number] = [0.2, -0.1, 1.9];
    let frame = 0;
    const timer = setInterval(() => cam.send(detections(frame++, positionCam)), 20);
    const targetId = ((await robot.next('poses')).targets as { targetId: string }[])[0].targetId;
    await sleep(500);
    expect(
      [...channels.values()]
        .filter((c) => c.topic.startsWith(`/roundel/${targetId}/`))
        .map((c) => `${c.topic} ${c.encoding} ${c.schemaName} ${c.schemaEncoding}`)
        .sort(),
    ).toEqual([
      `/roundel/${targetId}/pose json foxglove.PoseInFrame jsonschema`,
      `/roundel/${targetId}/pose_stamped cdr geometry_msgs/msg/PoseStamped ros2msg`,
    ]);
    const from = decoded.length,
      robotFrom = robot.messages.length,
      timesFrom = times.length;
    const t0 = Date.now();
    await sleep(2000);
    const seconds = (Date.now() - t0) / 1000;
    clearInterval(timer);
    const window = decoded.slice(from);
    const rate = (topic: string) => window.filter((m) => m.topic === topic).length / seconds;
    const hubRate = robot.messages.slice(robotFrom).filter((m) => m.type === 'poses').length / seconds;
    const rates = Object.fromEntries(
      [
        `/roundel/${targetId}/pose`,
        `/roundel/${targetId}/pose_stamped`,
        '/roundel/targets',
        '/roundel/poses',
        '/roundel/scene',
        '/tf',
        '/roundel/cameras',
      ].map((t) => [t, rate(t)]),
    );
    const timeRate = (times.length - timesFrom) / seconds;
    console.log(
      `hub poses ${hubRate.toFixed(1)}/s; Foxglove messages/s ${Object.entries(rates)
        .map(([t, r]) => `${t} ${r.toFixed(1)}`)
        .join(', ')}; time ${timeRate.toFixed(1)}/s; ${decoded.length} messages decoded, ${invalid.length} invalid`,
    );
    expect(invalid).toEqual([]);
    // The validators are not vacuous: a message missing its fields fails each fixed channel's schema.
    for (const c of channels.values()) if (c.encoding === 'json') expect(validators.get(c.id)!({ unexpected: 1 }), c.topic).toBe(false);
    for (const t of [`/roundel/${targetId}/pose`, `/roundel/${targetId}/pose_stamped`, '/roundel/targets', '/roundel/poses']) {
      expect(rates[t], t).toBeGreaterThan(hubRate * 0.9);
      expect(rates[t], t).toBeLessThan(hubRate * 1.1 + 1);
    }
    for (const t of ['/roundel/scene', '/tf', '/roundel/cameras']) expect(rates[t], t).toBeGreaterThan(1);
    expect(timeRate).toBeGreaterThan(5);
    const hubNowNs = BigInt(Date.now()) * 1_000_000n;
    expect(Number((hubNowNs - times[times.length - 1]) / 1_000_000n)).toBeLessThan(1000);

    // The values: the PoseStamped (CDR) and the PoseInFrame say the same world position, the hub's.
    const want = [0, 1, 2].map(
      (i) => slot.R[i * 3] * positionCam[0] + slot.R[i * 3 + 1] * positionCam[1] + slot.R[i * 3 + 2] * positionCam[2] + slot.t[i],
    );
    const ros = window.filter((m) => m.topic === `/roundel/${targetId}/pose_stamped`).at(-1)!.value as {
      header: { frame_id: string; stamp: { sec: number; nanosec: number } };
      pose: { position: { x: number; y: number; z: number } };
    };
    const fox = window.filter((m) => m.topic === `/roundel/${targetId}/pose`).at(-1)!.value as {
      frame_id: string;
      pose: { position: { x: number; y: number; z: number } };
    };
    expect(ros.header.frame_id).toBe('world');
    expect(fox.frame_id).toBe('world');
    for (const [k, i] of [
      ['x', 0],
      ['y', 1],
      ['z', 2],
    ] as const) {
      expect(ros.pose.position[k]).toBeCloseTo(want[i], 3);
      expect(fox.pose.position[k]).toBeCloseTo(want[i], 3);
    }
    const tf = window.filter((m) => m.topic === '/tf').at(-1)!.value as {
      transforms: { parent_frame_id: string; child_frame_id: string; translation: { x: number; y: number; z: number } }[];
    };
    const camTf = tf.transforms.find((x) => x.child_frame_id === 'camera_r0c0')!;
    expect(camTf.parent_frame_id).toBe('world');
    expect([camTf.translation.x, camTf.translation.y, camTf.translation.z]).toEqual(slot.t);
    const scene = window.filter((m) => m.topic === '/roundel/scene').at(-1)!.value as {
      entities: { id: string; lines: { points: unknown[] }[]; spheres: unknown[] }[];
    };
    expect(scene.entities.find((e) => e.id === 'camera_r0c0')!.lines[0].points.length).toBe(32);
    expect(scene.entities.find((e) => e.id === `target_${targetId}`)!.spheres).toHaveLength(1);
    const cams = window.filter((m) => m.topic === '/roundel/cameras').at(-1)!.value as { cameras: { deviceId: string; state: string }[] };
    expect(cams.cameras.find((c) => c.deviceId === 'fox-phone')).toMatchObject({ state: 'active' });
    const events = decoded.filter((m) => m.topic === '/roundel/events').map((m) => m.value as { kind: string; camera: string });
    expect(events.some((e) => e.kind === 'join' && e.camera === 'r0c0')).toBe(true);
    cam.close();
    robot.close();
    client.close();
    ws.close();
  });
});
