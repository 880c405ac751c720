// Robots subscribe by marker ID through a real hub over WebSocket: a camera streams two coded markers (with a
// momentary misread), a robot client asks for ['m3'] and gets marker 3 only, with markerId, idConfidence and yaw.
import WebSocket from 'ws';
import { afterEach, describe, expect, it } from 'vitest';
import { fromWebSocketCtor, markerTargetId, RoundelClient } from '@roundel/client';
import type { Pose } from '@roundel/protocol';
import { connectCamera, detections, sleep, startHub, type TestHub } from './hub-helpers.ts';

let hub: TestHub | undefined;
afterEach(async () => {
  await hub?.dispose();
  hub = undefined;
});

/** One camera frame with coded markers 3 (at camera x = 0.1, plane yaw 0.4) and 8; frame 20 misreads marker 3 as 8. */
function frame(f: number) {
  const m = detections(f, [0.1, -0.2, 2]) as unknown as { targets: Record<string, unknown>[] };
  const a = m.targets[0];
  const b = {
    ...a,
    positionCam: [-0.4, 0.3, 2],
    u: 500,
    v: 330,
    ellipse: { cx: 500, cy: 330, a: 30, b: 29, angle: 0.1 },
    id: 8,
    idConfidence: 0.9,
    yaw: -1,
  };
  Object.assign(a, f === 20 ? { id: 8, idConfidence: 1 } : { id: 3, idConfidence: 0.85, yaw: 0.4 });
  m.targets.push(b);
  return m;
}

describe('robots subscribe by marker ID', () => {
  it("subscribe { targets: ['m3'] } delivers only marker 3, under one name, with markerId, idConfidence and world yaw", async () => {
    hub = await startHub();
    const cam = await connectCamera(hub, 'ids-cam', 'r0c0');
    const poses: Pose[] = [];
    const robot = new RoundelClient({
      url: hub.wsUrl,
      token: hub.readToken,
      role: 'robot',
      targets: [markerTargetId(3)],
      pingIntervalMs: 0,
      createSocket: fromWebSocketCtor(WebSocket as never, { options: hub.caCert ? { ca: hub.caCert } : { rejectUnauthorized: false } }),
    });
    robot.on('pose', (p) => poses.push(p));
    await new Promise<void>((resolve) => robot.on('connected', () => resolve()));
    for (let f = 0; f < 60; f++) {
      cam.send(frame(f));
      await sleep(10);
    }
    await sleep(200);
    robot.close();
    cam.close();
    expect(poses.length).toBeGreaterThan(30);
    expect(new Set(poses.map((p) => p.targetId))).toEqual(new Set(['m3']));
    expect(poses.every((p) => p.markerId === 3 && p.idConfidence! > 0.8)).toBe(true);
    // downward origin camera: world x = camera x, world y = −camera y; heading = −plane yaw
    const last = poses.at(-1)!;
    expect(last.position[0]).toBeCloseTo(0.1, 2);
    expect(last.position[1]).toBeCloseTo(0.2, 2);
    expect(last.yaw).toBeCloseTo(-0.4, 6);
  });
});
