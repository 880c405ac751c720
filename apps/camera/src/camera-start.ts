// Opens the phone's camera into the detector worker: restarts are serialised, a start that fails or hangs is retried
// with a back-off, and the calibration stored for the resolution it opened at is applied.
import { startCapture } from './capture.ts';
import * as store from './storage.ts';
import { hooks, reportError } from './test-hooks.ts';
import type { Tracker } from './tracking.ts';
import { hideNotice, notice } from './ui.ts';

/** How long one camera start may take before it counts as failed, and the waits before each retry. */
const CAMERA_START_TIMEOUT_MS = 10_000;
const CAMERA_START_DELAYS_MS = [500, 1500, 3000, 6000];
/** Frame rate asked for while the hub has this camera paused, fps (saves battery; resume restores the full rate). */
export const PAUSED_FPS = 5;

/** `p`, or a TimeoutError after `ms` (then `onLate` runs, so the caller can release what `p` still delivers). */
function withTimeout<T>(p: Promise<T>, ms: number, onLate: () => void): Promise<T> {
  return new Promise<T>((resolve, reject) => {
    const t = setTimeout(() => {
      onLate();
      reject(Object.assign(new Error(`no camera after ${ms / 1000} s`), { name: 'TimeoutError' }));
    }, ms);
    p.then(
      (v) => {
        clearTimeout(t);
        resolve(v);
      },
      (e: unknown) => {
        clearTimeout(t);
        reject(e);
      },
    );
  });
}

export class CameraStart {
  // Restarts are serialised: a request made while one runs is folded into one more restart after it (settings may have
  // changed again meanwhile).
  private restarting: Promise<void> | null = null;
  private restartAgain = false;

  constructor(
    private t: Tracker,
    private video: HTMLVideoElement,
  ) {}

  /** (Re)opens the camera at the saved resolution, else the hub's ideal size. */
  async restart(): Promise<void> {
    if (this.restarting) {
      this.restartAgain = true;
      return this.restarting;
    }
    this.restarting = (async () => {
      do {
        this.restartAgain = false;
        await this.open();
      } while (this.restartAgain);
    })();
    try {
      await this.restarting;
    } finally {
      this.restarting = null;
    }
  }

  private async open(): Promise<void> {
    const t = this.t;
    t.capture?.stop();
    t.capture = null;
    const res = store.savedResolution() ?? { width: t.settings.detector.idealWidth, height: t.settings.detector.idealHeight };
    const forceBitmap = new URLSearchParams(location.search).get('path') === 'bitmap';
    for (let attempt = 0; ; attempt++) {
      try {
        const started = startCapture({ width: res.width, height: res.height, fps: t.settings.detector.maxFps }, this.video, t.worker, {
          forceBitmap,
        });
        const cap = await withTimeout(started, CAMERA_START_TIMEOUT_MS, () => {
          // a start that returns after we gave up must not keep the camera open
          void started.then(
            (late) => late.stop(),
            () => {},
          );
        });
        t.capture = cap;
        if (t.paused) await cap.setFrameRate(PAUSED_FPS);
        hooks.capture = { width: cap.width, height: cap.height, fps: cap.fps, path: cap.path, pixelFormat: '' };
        t.toWorker({ type: 'frameRate', fps: cap.fps });
        const cal =
          store.savedCalibration(cap.width, cap.height) ??
          (await store.loadCalibration(hooks.deviceId, cap.width, cap.height)) ??
          t.calibration;
        if (cal) t.useCalibration(cal, false);
        else t.toWorker({ type: 'camera', camera: null });
        hideNotice();
        return;
      } catch (err) {
        const text = err instanceof Error ? `${err.name}: ${err.message}` : String(err);
        const retryable = !(
          err instanceof Error &&
          (err.name === 'NotAllowedError' || err.name === 'SecurityError' || err.name === 'OverconstrainedError')
        );
        reportError(`camera (attempt ${attempt + 1}): ${text}`);
        if (!retryable || attempt + 1 >= CAMERA_START_DELAYS_MS.length) {
          notice(`The camera did not start (${text}). Allow camera access for this page, then reload.`);
          return;
        }
        notice(`The camera did not start (${text}); trying again…`);
        await new Promise((r) => setTimeout(r, CAMERA_START_DELAYS_MS[attempt]));
        if (this.restartAgain) return; // newer settings arrived: the next restart opens the camera with them
      }
    }
  }
}
