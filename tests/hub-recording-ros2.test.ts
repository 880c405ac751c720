// A recording the real hub made, read back with @mcap/core's indexed reader: every message decoded, the ros2msg/CDR
// channels with the ROS 2 deserializer (@foxglove/rosmsg2-serialization's MessageReader over @foxglove/rosmsg's parsed
// definitions), the JSON channels against their JSON Schemas; the topics and schemas are those of the live endpoint.
import { openMcap } from './hub-outputs.ts';
import { McapIndexedReader } from '@mcap/core';
import { parse } from '@foxglove/rosmsg';
import { MessageReader } from '@foxglove/rosmsg2-serialization';
import { Ajv2020 } from 'ajv/dist/2020.js';
import { afterAll, describe, expect, it } from 'vitest';
import { connectCamera, connectDashboard, connectRobot, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

const ajv = new Ajv2020({ strict: false, formats: { 'date-time': (x: string) => !Number.isNaN(Date.parse(x)) } });

describe('hub recordings ROS 2 can read', () => {
  let hub: TestHub;
  afterAll(async () => {
    await hub?.dispose();
  });

  it('decodes every message of an MCAP the hub recorded; PoseStamped (CDR) is the world position the hub published', async () => {
    hub = await startHub();
    const d = await connectDashboard(hub);
    const slot = ((await d.next('config')).slots as { slot: string; worldFromCamera: { R: number[]; t: number[] } }[]).find(
      (s) => s.slot === 'r0c0',
    )!.worldFromCamera;
    d.send({ type: 'recording', action: 'start', requestId: 'rec' });
    await d.next((m) => m.type === 'ack' && m.ref === 'recording');
    const mcapPath = (
      (await d.next((m) => m.type === 'config' && (m.recording as { active: boolean }).active)).recording as { path: string }
    ).path;
    const robot = await connectRobot(hub);
    const cam = await connectCamera(hub, 'ros2-phone', 'r0c0');
    const positionCam: [number, number, number] = [-0.15, 0.2, 2.1];
    let frame = 0;
    const timer = setInterval(() => cam.send(detections(frame++, positionCam)), 20);
    await robot.next('poses');
    await sleep(1500);
    clearInterval(timer);
    cam.close();
    await sleep(300);
    d.send({ type: 'recording', action: 'stop', requestId: 'stop' });
    await d.next((m) => m.type === 'ack' && m.requestId === 'stop');
    const published = robot.messages.filter((m) => m.type === 'poses').length;

    const reader = await openMcap(mcapPath, McapIndexedReader);
    const decoders = new Map<number, (data: Uint8Array) => unknown>();
    for (const ch of reader.channelsById.values()) {
      const schema = reader.schemasById.get(ch.schemaId)!;
      const text = new TextDecoder().decode(schema.data);
      if (ch.messageEncoding === 'cdr') {
        expect(schema.encoding).toBe('ros2msg');
        const r = new MessageReader(parse(text, { ros2: true }));
        decoders.set(ch.id, (data) => r.readMessage(data));
      } else {
        expect([ch.messageEncoding, schema.encoding]).toEqual(['json', 'jsonschema']);
        const validate = ajv.compile(JSON.parse(text));
        decoders.set(ch.id, (data) => {
          const v = JSON.parse(new TextDecoder().decode(data));
          if (!validate(v)) throw new Error(`${ch.topic}: ${JSON.stringify(validate.errors).slice(0, 300)}`);
          return v;
        });
      }
    }
    const byTopic = new Map<string, unknown[]>();
    let decoded = 0;
    for await (const m of reader.readMessages()) {
      const ch = reader.channelsById.get(m.channelId)!;
      const v = decoders.get(ch.id)!(m.data);
      decoded++;
      byTopic.set(ch.topic, [...(byTopic.get(ch.topic) ?? []), v]);
    }
    const total = Number(reader.statistics!.messageCount);
    const counts = Object.fromEntries([...byTopic].map(([t, v]) => [t, v.length]));
    console.log(`recording: ${decoded} of ${total} messages decoded (${JSON.stringify(counts)}); robot saw ${published} poses messages`);
    expect(decoded).toBe(total);
    const ros2Topic = [...byTopic.keys()].find((t) => t.endsWith('/pose_stamped'))!;
    expect(ros2Topic).toMatch(/^\/roundel\/t\d+\/pose_stamped$/);
    // Every pose the hub published is in the recording, in both encodings, and as a PoseStamped it is the hub's world position.
    expect(counts['/roundel/poses']).toBe(published);
    expect(counts[ros2Topic]).toBe(published);
    expect(counts[ros2Topic.replace('_stamped', '')]).toBe(published);
    expect(counts['/roundel/targets']).toBe(published);
    expect(counts['/tf']).toBeGreaterThanOrEqual(2);
    expect(counts['/roundel/scene']).toBe(counts['/tf']);
    expect(counts['/roundel/events']).toBeGreaterThanOrEqual(1);
    const want = [0, 1, 2].map(
      (i) => slot.R[i * 3] * positionCam[0] + slot.R[i * 3 + 1] * positionCam[1] + slot.R[i * 3 + 2] * positionCam[2] + slot.t[i],
    );
    const last = byTopic.get(ros2Topic)!.at(-1) as {
      header: { frame_id: string; stamp: { sec: number; nanosec: number } };
      pose: { position: { x: number; y: number; z: number }; orientation: { w: number } };
    };
    expect(last.header.frame_id).toBe('world');
    expect(Math.abs(last.header.stamp.sec * 1000 + last.header.stamp.nanosec / 1e6 - Date.now())).toBeLessThan(10_000);
    expect(last.pose.position.x).toBeCloseTo(want[0], 3);
    expect(last.pose.position.y).toBeCloseTo(want[1], 3);
    expect(last.pose.position.z).toBeCloseTo(want[2], 3);
    expect(last.pose.orientation.w).toBe(1);
    robot.close();
    d.close();
  });
});
