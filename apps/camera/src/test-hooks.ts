// Test and debugging hooks (window.__roundel): what the page does, read by the browser suites in tests/.
import { DEFAULT_DETECTOR_SETTINGS, DEFAULT_HANDOFF_SETTINGS, type Battery, type CameraSettings } from '@roundel/protocol';
import type { HubLink } from '@roundel/client';
import { newCalibrationHooks, type CalibrationHooks } from './calibration-screen.ts';
import * as store from './storage.ts';
import { emptyCounters, type FrameResult, type FrameTimings, type WorkerCounters } from './worker/messages.ts';

export interface TimingSample extends FrameTimings {
  sendMs: number;
  frameId: number;
  atMs: number;
}

export interface RoundelHooks {
  deviceId: string;
  connection: HubLink['kind'];
  slot: string | null;
  state: 'active' | 'paused' | 'searching';
  paused: boolean;
  /** Frames the worker processed / read / skipped (from its counters). */
  counters: WorkerCounters;
  processed: number;
  detectionsSent: number;
  capture: { width: number; height: number; fps: number; path: string; pixelFormat: string } | null;
  lastTimings: TimingSample | null;
  /** The last 600 per-frame timings. */
  timings: TimingSample[];
  lastResult: FrameResult | null;
  settings: CameraSettings;
  uncalibrated: boolean;
  errors: string[];
  /** performance.now() when the last resume arrived and when the next frame after it was processed. */
  resumeAtMs: number | null;
  firstFrameAfterResumeMs: number | null;
  wakeLock: boolean;
  battery: Battery | undefined;
  /** Results of the last "Measure this phone" run. */
  deviceReport: { width: number; height: number; fps: number; msPerFrame: number }[] | null;
  /** Device report on recorded (synthetic) frames: detect + locate in the worker, no camera. */
  deviceReportFrames: { width: number; height: number; fps: number; msPerFrame: number; targets: number }[] | null;
  /** Calibration screen state (see calibration-screen.ts). */
  calibration: CalibrationHooks;
  /** Overlap check: per frame edge, whether a marker is seen whole near it (null while the check is off). */
  overlap: { left: boolean; right: boolean; top: boolean; bottom: boolean } | null;
  /** Each "Import calibration…" in order: the format and size used, or the message shown. */
  calibrationImports: ({ ok: true; format: string; width: number; height: number } | { ok: false; message: string })[];
}

/** The settings this page starts with: the last ones the hub sent, else the protocol's defaults. */
export const settings0: CameraSettings = store.savedSettings() ?? {
  detector: { ...DEFAULT_DETECTOR_SETTINGS },
  handoff: { ...DEFAULT_HANDOFF_SETTINGS },
};

export const hooks: RoundelHooks = {
  deviceId: store.deviceId(),
  connection: 'connecting',
  slot: null,
  state: 'searching',
  paused: false,
  counters: emptyCounters(),
  processed: 0,
  detectionsSent: 0,
  capture: null,
  lastTimings: null,
  timings: [],
  lastResult: null,
  settings: settings0,
  uncalibrated: true,
  errors: [],
  resumeAtMs: null,
  firstFrameAfterResumeMs: null,
  wakeLock: false,
  battery: undefined,
  deviceReport: null,
  deviceReportFrames: null,
  calibration: newCalibrationHooks(),
  overlap: null,
  calibrationImports: [],
};
(window as unknown as { __roundel: RoundelHooks }).__roundel = hooks;

/** Keeps the last 50 problems for the tests and the console. */
export function reportError(text: string): void {
  hooks.errors.push(text);
  if (hooks.errors.length > 50) hooks.errors.shift();
  console.warn(text);
}
