import { describe, expect, it } from 'vitest';
import {
  HubToRosbridge,
  parsePoseTopic,
  parseRosbridge,
  poseTopic,
  rosTime,
  toPoseStamped,
  toPoseWithCovarianceStamped,
  type Pose,
} from './index.ts';

const pose: Pose = {
  targetId: 't0',
  position: [1.25, -0.5, 0.01],
  velocity: [0.1, 0, 0],
  covariance: [1e-6, 2e-7, 0, 2e-7, 2e-6, 0, 0, 0, 4e-6],
  cameras: ['r0c0'],
  latencyMs: 12,
  timeMs: 1765544700786.5,
};

describe('rosbridge', () => {
  it('parses what roslib 2 sends for Topic.subscribe / unsubscribe', () => {
    // Frames captured from roslib 2.1 (Topic.subscribe, Topic.unsubscribe, Ros.getTopics) against a ws server.
    const sub =
      '{"op":"subscribe","id":"subscribe:/roundel/t0/pose:3c1d1724-b94d-4511-a81a-626d2ea9f5b8","type":"geometry_msgs/PoseStamped","topic":"/roundel/t0/pose","compression":"none","throttle_rate":0,"queue_length":0}';
    expect(parseRosbridge(sub)).toEqual({ ok: true, message: JSON.parse(sub) });
    expect(
      parseRosbridge(
        '{"op":"unsubscribe","id":"subscribe:/roundel/t0/pose:3c1d1724-b94d-4511-a81a-626d2ea9f5b8","topic":"/roundel/t0/pose"}',
      ).ok,
    ).toBe(true);
    expect(
      parseRosbridge(
        '{"op":"call_service","id":"call_service:rosapi/topics:d22e2148-ad34-4f2f-920e-947b72f71d82","service":"rosapi/topics","args":{}}',
      ).ok,
    ).toBe(true);
    expect(parseRosbridge('{"op":"set_level","level":"error"}').ok).toBe(true);
  });

  it('rejects bad frames with the same codes as parseMessage', () => {
    expect(parseRosbridge('{"op":"send_action_goal"}')).toMatchObject({ ok: false, code: 'unknownType', ref: 'send_action_goal' });
    expect(parseRosbridge('{"op":"subscribe","topic":""}')).toMatchObject({ ok: false, code: 'badMessage' });
    expect(parseRosbridge('{"op":"subscribe","topic":"/a","throttle_rate":"fast"}')).toMatchObject({
      code: 'badMessage',
      message: 'throttle_rate: expected number, received string',
    });
    expect(parseRosbridge('{"topic":"/a"}')).toMatchObject({ code: 'badMessage' });
    expect(parseRosbridge('{op')).toMatchObject({ code: 'badJson' });
    expect(parseRosbridge('x'.repeat(200), { maxBytes: 100 })).toMatchObject({ code: 'tooLarge' });
  });

  it('pose topics', () => {
    expect(poseTopic('t3')).toBe('/roundel/t3/pose');
    expect(parsePoseTopic('/roundel/t3/pose')).toBe('t3');
    expect(parsePoseTopic('/roundel/t3/pose/x')).toBeNull();
    expect(parsePoseTopic('/other/t3/pose')).toBeNull();
  });

  it('toPoseStamped: both stamp spellings, position in metres, identity orientation without yaw', () => {
    const msg = toPoseStamped(pose);
    expect(msg.header).toEqual({ stamp: { sec: 1765544700, nanosec: 786500000, secs: 1765544700, nsecs: 786500000 }, frame_id: 'world' });
    expect(msg.pose.position).toEqual({ x: 1.25, y: -0.5, z: 0.01 });
    expect(msg.pose.orientation).toEqual({ x: 0, y: 0, z: 0, w: 1 });
    expect(HubToRosbridge.safeParse({ op: 'publish', topic: poseTopic('t0'), msg }).success).toBe(true);
  });

  it('toPoseStamped: yaw about +z (REP 103), explicit frame and stamp', () => {
    const msg = toPoseStamped({ ...pose, yaw: Math.PI / 2 }, 'map', 2500);
    expect(msg.header.frame_id).toBe('map');
    expect(msg.header.stamp).toMatchObject({ sec: 2, nanosec: 500_000_000 });
    expect(msg.pose.orientation.z).toBeCloseTo(Math.SQRT1_2, 12);
    expect(msg.pose.orientation.w).toBeCloseTo(Math.SQRT1_2, 12);
    expect(() => toPoseStamped({ ...pose, timeMs: undefined })).toThrow(/stampMs is required/);
    expect(() => rosTime(-1)).toThrow(/stampMs must be a finite number >= 0/);
  });

  it('toPoseWithCovarianceStamped puts the 3×3 position covariance in the 6×6', () => {
    const c = toPoseWithCovarianceStamped(pose).pose.covariance;
    expect(c).toHaveLength(36);
    expect([c[0], c[1], c[6], c[7], c[14]]).toEqual([1e-6, 2e-7, 2e-7, 2e-6, 4e-6]);
    expect([c[21], c[28], c[35]]).toEqual([1e6, 1e6, 1e6]);
  });
});
