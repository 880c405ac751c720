import { mkdtemp, open, readFile, rm } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';
import { afterAll, describe, expect, it } from 'vitest';
import { driveCoordinator, SimWorld, waypointsPath } from '../sim/index.ts';
import { Coordinator } from './index.ts';
import { CSV_HEADER, MCAP_POSES_TOPIC, Recorder } from './recorder.ts';

const dirs: string[] = [];
afterAll(async () => {
  for (const d of dirs) await rm(d, { recursive: true, force: true });
});

describe('Recorder', () => {
  it('writes every published pose to CSV and MCAP; both read back with the same count', async () => {
    const dir = await mkdtemp(join(tmpdir(), 'roundel-rec-'));
    dirs.push(dir);
    const world = new SimWorld({
      rows: 1,
      cols: 2,
      targets: [
        {
          path: waypointsPath(
            [
              [0, 0],
              [2.2, 0],
            ],
            0.5,
            0.5,
          ),
        },
        {
          path: waypointsPath(
            [
              [2.2, 0.3],
              [0.5, 0.3],
            ],
            0.4,
            0.5,
          ),
        },
      ],
    });
    const coord = new Coordinator({ grid: world.grid(), now: () => world.timeMs });
    const rec = new Recorder({ dir, baseName: 'run1', now: () => world.timeMs });
    const paths = await rec.start();
    expect(rec.active).toBe(true);
    let published = 0;
    let publishes = 0;
    const orig = coord.onDetections.bind(coord);
    coord.onDetections = (id, msg, t) => {
      const r = orig(id, msg, t);
      if (r.poses.length) {
        rec.record(t, r.poses);
        published += r.poses.length;
        publishes++;
      }
      return r;
    };
    driveCoordinator(world, coord, { frames: 30 * 5 });
    const live = rec.status();
    expect(live).toMatchObject({ active: true, poses: published });
    expect(live.durationMs).toBeCloseTo(5000, -2);
    expect(live.csvBytes).toBeGreaterThan(published * 50);
    const sum = await rec.stop();
    expect(sum.csvBytes).toBe(live.csvBytes);
    expect(rec.active).toBe(false);
    expect(published).toBeGreaterThan(250);
    expect(sum.poses).toBe(published);
    expect(sum.durationMs).toBeCloseTo(5000, -2);
    expect(sum.csvBytes).toBeGreaterThan(0);
    expect(sum.mcapBytes).toBeGreaterThan(0);

    const lines = (await readFile(paths.csvPath!, 'utf8')).trimEnd().split('\n');
    expect(lines[0]).toBe(CSV_HEADER);
    expect(lines.length - 1).toBe(published);
    const row = lines[lines.length - 1].split(',');
    expect(row).toHaveLength(CSV_HEADER.split(',').length);
    expect(['t1', 't2']).toContain(row[1]);

    // Indexed reader (what Foxglove uses for files).
    const fh = await open(paths.mcapPath!, 'r');
    const size = (await fh.stat()).size;
    const reader = await McapIndexedReader.Initialize({
      readable: {
        size: async () => BigInt(size),
        read: async (offset, length) => {
          const buf = new Uint8Array(Number(length));
          await fh.read(buf, 0, Number(length), Number(offset));
          return buf;
        },
      },
    });
    const topics = [...reader.channelsById.values()].map((c) => c.topic).sort();
    expect(topics).toEqual([
      '/roundel/cameras',
      '/roundel/events',
      MCAP_POSES_TOPIC,
      '/roundel/scene',
      '/roundel/t1/pose',
      '/roundel/t1/pose_stamped',
      '/roundel/t2/pose',
      '/roundel/t2/pose_stamped',
      '/roundel/targets',
      '/tf',
    ]);
    expect([...reader.schemasById.values()].map((s) => `${s.name} ${s.encoding}`).sort()).toEqual([
      'foxglove.FrameTransforms jsonschema',
      'foxglove.PoseInFrame jsonschema',
      'foxglove.PosesInFrame jsonschema',
      'foxglove.SceneUpdate jsonschema',
      'geometry_msgs/msg/PoseStamped ros2msg',
      'roundel.Cameras jsonschema',
      'roundel.HandoffEvent jsonschema',
      'roundel.Poses jsonschema',
    ]);
    let poseMsgs = 0,
      perTarget = 0,
      cdr = 0,
      all = 0;
    const dec = new TextDecoder();
    for await (const m of reader.readMessages()) {
      const ch = reader.channelsById.get(m.channelId)!;
      if (ch.messageEncoding === 'cdr') {
        cdr++;
        continue;
      }
      const data = JSON.parse(dec.decode(m.data));
      if (ch.topic === MCAP_POSES_TOPIC) {
        poseMsgs++;
        expect(data.type).toBe('poses');
        expect(data.targets.length).toBeGreaterThan(0);
      } else if (ch.topic === '/roundel/targets') {
        all++;
        expect(data.poses.length).toBeGreaterThan(0);
      } else {
        perTarget++;
        expect(data.frame_id).toBe('world');
        expect(typeof data.pose.position.x).toBe('number');
      }
    }
    await fh.close();
    expect(poseMsgs).toBe(publishes);
    expect(all).toBe(publishes);
    expect(perTarget).toBe(published);
    expect(cdr).toBe(published);

    // Stream reader agrees.
    const stream = new McapStreamReader();
    stream.append(await readFile(paths.mcapPath!));
    let n = 0;
    for (let rec2; (rec2 = stream.nextRecord());) if (rec2.type === 'Message') n++;
    expect(n).toBe(2 * publishes + 2 * published);
  });

  it('rejects bad options and double start/stop with clear errors', async () => {
    expect(() => new Recorder({ dir: '' })).toThrow(/options.dir/);
    expect(() => new Recorder({ dir: '/tmp', formats: ['xml' as never] })).toThrow(/formats/);
    const dir = await mkdtemp(join(tmpdir(), 'roundel-rec-'));
    dirs.push(dir);
    const rec = new Recorder({ dir, formats: ['csv'] });
    await expect(rec.stop()).rejects.toThrow(/not recording/);
    const p = await rec.start();
    expect(p.mcapPath).toBeNull();
    await expect(rec.start()).rejects.toThrow(/already recording/);
    const s = await rec.stop();
    expect(s.poses).toBe(0);
    expect((await readFile(p.csvPath!, 'utf8')).trim()).toBe(CSV_HEADER);
  });
});
