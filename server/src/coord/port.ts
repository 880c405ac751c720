// Adapter with the shape server/src/coordination.ts expects (CoordinatorPort): cameras named by slot id, wire events.
import type { Calibration, Detections, GridConfig, HandoffEvent, HubSettings, Pause, Pose, Pose3, Resume } from '@roundel/protocol';
import { Coordinator, type StepResult, toHandoffEvent } from './coordinator.ts';

export interface PortOutput { poses: Pose[]; commands: { cameraId: string; message: Pause | Resume }[]; events: HandoffEvent[] }

export interface PortInit { grid: GridConfig; registrations: Record<string, Pose3>; settings: HubSettings; now: () => number }

/** The Coordinator behind the transport's CoordinatorPort; `cameraId` in commands is the slot id. */
export function createCoordinatorPort(init: PortInit) {
  const coord = new Coordinator({ grid: init.grid, settings: { handoff: init.settings.handoff, fusion: init.settings.fusion }, now: init.now });
  for (const [slot, pose] of Object.entries(init.registrations)) coord.setSlotPose(slot, pose);
  const wire = (r: StepResult): PortOutput => ({ poses: r.poses, commands: r.commands, events: r.events.map(toHandoffEvent) });
  return {
    coordinator: coord,
    onDetections: (slot: string, msg: Detections, receiveTimeMs: number) => wire(coord.onDetections(slot, msg, receiveTimeMs)),
    onCameraJoin: (slot: string, info: { deviceId: string; calibration: Calibration | null }, _nowMs: number) =>
      wire(coord.addCamera(slot, slot, info.calibration ?? undefined)),
    onCameraLeave: (slot: string, _nowMs: number) => wire(coord.removeCamera(slot)),
    setGrid(grid: GridConfig, registrations: Record<string, Pose3>) {
      coord.setGrid(grid);
      for (const slot of Object.keys(registrations)) coord.setSlotPose(slot, registrations[slot]);
    },
    setSettings: (settings: HubSettings) => void coord.setSettings({ handoff: settings.handoff, fusion: settings.fusion }),
    tick: (nowMs: number) => wire(coord.tick(nowMs)),
  };
}
