// Runs a SimWorld against a Coordinator without sockets: messages in, commands back to the virtual cameras.
import type { Pose } from '@roundel/protocol';
import type { CameraCommand, Coordinator, CoordEvent } from '../coord/index.ts';
import type { SimWorld } from './sim-world.ts';

export interface DriveLog {
  commands: { timeMs: number; frame: number; slot: string; type: 'pause' | 'resume'; reason: string }[];
  poses: (Pose & { receiveTimeMs: number; frame: number })[];
  events: CoordEvent[];
  /** Smallest number of running cameras seen after any call. */
  minActive: number;
  /** Frames processed. */
  frames: number;
}

export interface DriveOptions {
  frames: number;
  /** Called before each frame (change settings, inspect state). */
  onFrame?: (frame: number, timeMs: number) => void;
  /** Register the sim's cameras with the coordinator first (default true). */
  addCameras?: boolean;
}

export function driveCoordinator(world: SimWorld, coord: Coordinator, opts: DriveOptions): DriveLog {
  const log: DriveLog = { commands: [], poses: [], events: [], minActive: Infinity, frames: 0 };
  if (opts.addCameras ?? true) for (const c of world.cameras) log.events.push(...coord.addCamera(c.slotId, c.model).events);
  const handle = (r: { poses: Pose[]; commands: CameraCommand[]; events: CoordEvent[] }, timeMs: number, frame: number) => {
    for (const c of r.commands) {
      world.apply(c.slot, c.message);
      log.commands.push({ timeMs, frame, slot: c.slot, type: c.message.type, reason: c.message.reason });
    }
    for (const p of r.poses) log.poses.push({ ...p, receiveTimeMs: timeMs, frame });
    log.events.push(...r.events);
    log.minActive = Math.min(log.minActive, coord.activeCount());
  };
  for (let f = 0; f < opts.frames; f++) {
    opts.onFrame?.(f, world.timeMs);
    for (const m of world.step()) {
      const r =
        m.message.type === 'detections'
          ? coord.onDetections(m.slotId, m.message, m.receiveTimeMs)
          : coord.onStatus(m.slotId, m.message, m.receiveTimeMs);
      handle(r, m.receiveTimeMs, f);
    }
    handle(coord.tick(world.timeMs), world.timeMs, f);
    log.frames++;
  }
  return log;
}
