// The stock roslib npm client (roslibjs 2.x) against the hub's rosbridge v2 endpoint.
import * as ROSLIB from 'roslib';
import WebSocket from 'ws';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { TestClient, connectCamera, connectDashboard, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

interface PoseStamped {
  header: { stamp: { sec: number; nanosec: number; secs: number; nsecs: number }; frame_id: string };
  pose: { position: { x: number; y: number; z: number }; orientation: { x: number; y: number; z: number; w: number } };
}

/** roslib's own transport over a `ws` socket that trusts the hub's local CA (roslib's default factory would reject it). */
class CaTrustingTransport extends ROSLIB.AbstractTransport {
  constructor(private socket: WebSocket) {
    super();
    socket.binaryType = 'arraybuffer';
    socket.onopen = (e) => this.emit('open', e);
    socket.onclose = (e) => this.emit('close', e);
    socket.onerror = (e) => this.emit('error', e);
    socket.onmessage = (e) => this.handleRawMessage(e.data);
  }
  send(message: unknown): void {
    this.socket.send(JSON.stringify(message));
  }
  close(): void {
    this.socket.close();
  }
  isConnecting(): boolean {
    return this.socket.readyState === WebSocket.CONNECTING;
  }
  isOpen(): boolean {
    return this.socket.readyState === WebSocket.OPEN;
  }
  isClosing(): boolean {
    return this.socket.readyState === WebSocket.CLOSING;
  }
  isClosed(): boolean {
    return this.socket.readyState === WebSocket.CLOSED;
  }
}

function rosConnect(url: string, ca: string | null): Promise<ROSLIB.Ros> {
  const ros = ca
    ? new ROSLIB.Ros({ transportFactory: async (u: string) => new CaTrustingTransport(new WebSocket(u, { ca })) })
    : new ROSLIB.Ros({});
  return new Promise((resolve, reject) => {
    ros.on('connection', () => resolve(ros));
    ros.on('error', (e) => reject(new Error(`roslib could not connect: ${String((e as { message?: string })?.message ?? e)}`)));
    ros.connect(url).catch(reject);
  });
}

/** A camera in r0c0 sending one target every 20 ms until stopped. */
function feed(cam: TestClient, positionCam: [number, number, number]) {
  let frame = 0;
  const timer = setInterval(() => cam.send(detections(frame++, positionCam)), 20);
  return () => clearInterval(timer);
}

async function expectedWorld(hub: TestHub, positionCam: [number, number, number]) {
  const d = await connectDashboard(hub);
  const config = await d.next('config');
  d.close();
  const pose = (config.slots as { slot: string; worldFromCamera: { R: number[]; t: number[] } }[]).find(
    (s) => s.slot === 'r0c0',
  )!.worldFromCamera;
  const R = pose.R,
    t = pose.t,
    p = positionCam;
  return [0, 1, 2].map((i) => R[i * 3] * p[0] + R[i * 3 + 1] * p[1] + R[i * 3 + 2] * p[2] + t[i]);
}

describe('rosbridge endpoint with the stock roslib client', () => {
  let hub: TestHub;
  beforeAll(async () => {
    hub = await startHub();
  });
  afterAll(async () => {
    await hub?.dispose();
  });

  it('subscribes to /roundel/<target>/pose and receives geometry_msgs/PoseStamped in the world frame', async () => {
    const positionCam: [number, number, number] = [0.3, -0.25, 1.8];
    const want = await expectedWorld(hub, positionCam);
    const cam = await connectCamera(hub, 'ros-phone', 'r0c0');
    const stop = feed(cam, positionCam);
    // Find the target id the hub gave the track from the native protocol, then subscribe with roslib.
    const robot = await TestClient.open(hub.wsUrl, hub);
    robot.send({ type: 'hello', protocolVersion: 1, role: 'robot', token: hub.readToken });
    const poses = await robot.next('poses', 5000);
    const targetId = (poses.targets as { targetId: string }[])[0].targetId;
    robot.close();

    const ros = await rosConnect(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub.caCert);
    const topic = new ROSLIB.Topic<PoseStamped>({ ros, name: `/roundel/${targetId}/pose`, messageType: 'geometry_msgs/PoseStamped' });
    const got: PoseStamped[] = [];
    topic.subscribe((m) => got.push(m));
    while (got.length < 5) await sleep(20);
    stop();
    topic.unsubscribe();
    const last = got[got.length - 1];
    expect(last.header.frame_id).toBe('world');
    expect(last.pose.position.x).toBeCloseTo(want[0], 3);
    expect(last.pose.position.y).toBeCloseTo(want[1], 3);
    expect(last.pose.position.z).toBeCloseTo(want[2], 3);
    expect(last.pose.orientation).toEqual({ x: 0, y: 0, z: 0, w: 1 });
    // Stamp is the hub clock (ms since the epoch) in both ROS 1 and ROS 2 spellings.
    const stampMs = last.header.stamp.sec * 1000 + last.header.stamp.nanosec / 1e6;
    expect(Math.abs(stampMs - Date.now())).toBeLessThan(5000);
    expect(last.header.stamp.secs).toBe(last.header.stamp.sec);
    // After unsubscribe nothing more arrives.
    const n = got.length;
    const stop2 = feed(cam, positionCam);
    await sleep(200);
    stop2();
    expect(got.length).toBe(n);
    ros.close();
    cam.close();
  });

  it('/roundel/poses gives a geometry_msgs/PoseArray of every target', async () => {
    const cam = await connectCamera(hub, 'ros-phone-2', 'r0c1');
    const stop = feed(cam, [0, 0, 2]);
    const ros = await rosConnect(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub.caCert);
    const topic = new ROSLIB.Topic<{ header: { frame_id: string }; poses: unknown[] }>({
      ros,
      name: '/roundel/poses',
      messageType: 'geometry_msgs/PoseArray',
    });
    const got: { header: { frame_id: string }; poses: unknown[] }[] = [];
    topic.subscribe((m) => got.push(m));
    while (got.length < 2) await sleep(20);
    stop();
    expect(got[0].header.frame_id).toBe('world');
    expect(got[0].poses.length).toBeGreaterThanOrEqual(1);
    ros.close();
    cam.close();
  });

  it('refuses the upgrade without a valid read token (HTTP 401, no data)', async () => {
    for (const q of ['', '?token=wrong-token-wrong-token']) {
      const ws = new WebSocket(`${hub.rosbridgeUrl}${q}`, { ca: hub.caCert ?? undefined });
      const status = await new Promise<number>((resolve) => {
        ws.on('unexpected-response', (_req, res) => resolve(res.statusCode ?? 0));
        ws.on('open', () => resolve(101));
        ws.on('error', () => undefined);
      });
      expect(status).toBe(401);
    }
  });

  it('answers unknown services with a failed service_response, unknown ops, bad topics and wrong types with a status error, and keeps the connection', async () => {
    const c = await TestClient.open(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub);
    c.send({ op: 'call_service', id: 'c1', service: '/turtle1/teleport_absolute' });
    c.send({ op: 'subscribe', id: 's1', topic: '/tf' });
    c.send({ op: 'subscribe', id: 's2', topic: '/roundel/t1/pose', type: 'sensor_msgs/Image' });
    c.send({ op: 'fly' });
    c.send('{"op":');
    while (c.messages.length < 5) await sleep(10);
    const replies = c.messages as unknown as {
      op: string;
      level?: string;
      msg?: string;
      id?: string;
      result?: boolean;
      values?: unknown;
    }[];
    expect(replies[0]).toMatchObject({ op: 'service_response', id: 'c1', service: '/turtle1/teleport_absolute', result: false });
    expect(String(replies[0].values)).toMatch(/does not exist; this hub answers \/rosapi\/topics/);
    const statuses = replies.slice(1);
    expect(statuses.every((m) => m.op === 'status' && m.level === 'error')).toBe(true);
    expect(statuses[0].msg).toMatch(/unknown topic \/tf/);
    expect(statuses[1].msg).toMatch(/PoseStamped/);
    expect(statuses[2].msg).toMatch(/unknownType/);
    expect(statuses[3].msg).toMatch(/badJson/);
    expect(c.closed).toBeNull();
    c.close();
  });

  it('rosapi through roslib: getTopics, getTopicType, getTopicsForType, get_time', async () => {
    const cam = await connectCamera(hub, 'ros-phone-3', 'r0c0');
    const stop = feed(cam, [0.1, 0.1, 2]);
    const robot = await TestClient.open(hub.wsUrl, hub);
    robot.send({ type: 'hello', protocolVersion: 1, role: 'robot', token: hub.readToken });
    const targetId = ((await robot.next('poses')).targets as { targetId: string }[])[0].targetId;
    robot.close();
    const ros = await rosConnect(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub.caCert);
    const topics = await new Promise<{ topics: string[]; types: string[] }>((resolve, reject) =>
      ros.getTopics(resolve, (e) => reject(new Error(e))),
    );
    expect(topics.topics[0]).toBe('/roundel/poses');
    expect(topics.types[0]).toBe('geometry_msgs/PoseArray');
    const i = topics.topics.indexOf(`/roundel/${targetId}/pose`);
    expect(i).toBeGreaterThan(0);
    expect(topics.types[i]).toBe('geometry_msgs/PoseStamped');
    expect(
      await new Promise<string>((resolve, reject) => ros.getTopicType(`/roundel/${targetId}/pose`, resolve, (e) => reject(new Error(e)))),
    ).toBe('geometry_msgs/PoseStamped');
    expect(await new Promise<string>((resolve, reject) => ros.getTopicType('/nope', resolve, (e) => reject(new Error(e))))).toBe('');
    const forType = await new Promise<string[]>((resolve, reject) =>
      ros.getTopicsForType('geometry_msgs/msg/PoseStamped', resolve, (e) => reject(new Error(e))),
    );
    expect(forType).toContain(`/roundel/${targetId}/pose`);
    expect(forType).not.toContain('/roundel/poses');
    const getTime = new ROSLIB.Service<Record<string, never>, { time: { sec: number; nanosec: number } }>({
      ros,
      name: '/rosapi/get_time',
      serviceType: 'rosapi/GetTime',
    });
    const time = await new Promise<{ time: { sec: number; nanosec: number } }>((resolve, reject) =>
      getTime.callService({}, resolve, (e) => reject(new Error(e))),
    );
    expect(Math.abs(time.time.sec * 1000 + time.time.nanosec / 1e6 - Date.now())).toBeLessThan(2000);
    stop();
    ros.close();
    cam.close();
  });

  it('two roslib subscriptions on one topic, unthrottled and throttle_rate 200 ms (and one PoseWithCovarianceStamped), are each delivered; unsubscribe ends only its own', async () => {
    const cam = await connectCamera(hub, 'ros-phone-4', 'r0c0');
    const stop = feed(cam, [-0.2, 0.1, 2]);
    const robot = await TestClient.open(hub.wsUrl, hub);
    robot.send({ type: 'hello', protocolVersion: 1, role: 'robot', token: hub.readToken });
    const targetId = ((await robot.next('poses')).targets as { targetId: string }[])[0].targetId;
    const ros = await rosConnect(`${hub.rosbridgeUrl}?token=${hub.readToken}`, hub.caCert);
    const name = `/roundel/${targetId}/pose`;
    const fast = new ROSLIB.Topic<PoseStamped>({ ros, name, messageType: 'geometry_msgs/PoseStamped' });
    const slow = new ROSLIB.Topic<PoseStamped>({ ros, name, messageType: 'geometry_msgs/PoseStamped', throttle_rate: 200 });
    const cov = new ROSLIB.Topic<{ pose: { covariance: number[] } }>({
      ros,
      name,
      messageType: 'geometry_msgs/PoseWithCovarianceStamped',
      throttle_rate: 100,
    });
    // roslib hands every publish on a topic to each of its Topic objects there; the hub sends one publish per subscription.
    // So the messages are told apart by their shape, counted once through one of the three.
    const shapes = { stamped: 0, withCovariance: 0 };
    fast.subscribe(() => undefined);
    slow.subscribe(() => undefined);
    cov.subscribe((m) => (m.pose.covariance ? shapes.withCovariance++ : shapes.stamped++));
    await sleep(300);
    const from = robot.messages.length;
    const s0 = { ...shapes };
    const t0 = Date.now();
    await sleep(2000);
    const seconds = (Date.now() - t0) / 1000;
    const hubRate = robot.messages.slice(from).filter((m) => m.type === 'poses').length / seconds;
    const withCovPerS = (shapes.withCovariance - s0.withCovariance) / seconds;
    const stampedPerS = (shapes.stamped - s0.stamped) / seconds;
    console.log(
      `hub poses ${hubRate.toFixed(1)}/s; at roslib: PoseStamped publishes ${stampedPerS.toFixed(1)}/s (unthrottled + 200 ms), PoseWithCovarianceStamped ${withCovPerS.toFixed(1)}/s (100 ms)`,
    );
    // PoseStamped: the unthrottled subscription at the hub's rate plus the 200 ms one at <= 5/s.
    expect(stampedPerS).toBeGreaterThan(hubRate * 0.8 + 3);
    expect(stampedPerS).toBeLessThan(hubRate * 1.2 + 6);
    // 100 ms throttle: at most 10/s, and about the hub's rate when that is slower.
    expect(withCovPerS).toBeGreaterThan(Math.min(hubRate, 10) * 0.6);
    expect(withCovPerS).toBeLessThanOrEqual(10.5);
    // Unsubscribing the unthrottled one (by its id) leaves the 200 ms one and the covariance one running.
    fast.unsubscribe();
    await sleep(300);
    const s1 = { ...shapes };
    const t1 = Date.now();
    await sleep(1500);
    const after = (shapes.stamped - s1.stamped) / ((Date.now() - t1) / 1000);
    console.log(`after unsubscribing the unthrottled one: PoseStamped ${after.toFixed(1)}/s`);
    expect(after).toBeGreaterThan(Math.min(hubRate, 5) * 0.6);
    expect(after).toBeLessThanOrEqual(5.5);
    expect(shapes.withCovariance).toBeGreaterThan(s1.withCovariance);
    stop();
    ros.close();
    robot.close();
    cam.close();
  });
});

describe("rosbridge over plain ws (tls: false) with roslib's default transport", () => {
  it('connects with no options at all and receives PoseStamped', async () => {
    const hub = await startHub({ tls: false });
    try {
      const cam = await connectCamera(hub, 'plain-phone', 'r0c0');
      const stop = feed(cam, [0, 0, 2]);
      const robot = await TestClient.open(hub.wsUrl, hub);
      robot.send({ type: 'hello', protocolVersion: 1, role: 'robot', token: hub.readToken });
      const targetId = ((await robot.next('poses')).targets as { targetId: string }[])[0].targetId;
      const ros = await rosConnect(`${hub.rosbridgeUrl}?token=${hub.readToken}`, null);
      const topic = new ROSLIB.Topic<PoseStamped>({ ros, name: `/roundel/${targetId}/pose`, messageType: 'geometry_msgs/msg/PoseStamped' });
      const got: PoseStamped[] = [];
      topic.subscribe((m) => got.push(m));
      while (got.length < 2) await sleep(20);
      stop();
      expect(got[0].header.frame_id).toBe('world');
      ros.close();
      robot.close();
      cam.close();
    } finally {
      await hub.dispose();
    }
  });
});
