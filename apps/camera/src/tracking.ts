// The tracking controller: the detector worker, the hub link, settings, pause/resume, frames → detections, status and
// clock pings. The screen (screen.ts), the menu (menu.ts) and the camera start (camera-start.ts) work through it.
import { detectorWasmUrl } from '@roundel/detector';
import type { Battery, CameraSettings, Calibration as CalibrationT, Detections, HubToCamera, Welcome } from '@roundel/protocol';
import { CameraStart, PAUSED_FPS } from './camera-start.ts';
import type { Capture } from './capture.ts';
import { HubConnection } from './hub-connection.ts';
import { batteryMonitor } from './power.ts';
import * as store from './storage.ts';
import { hooks, reportError, settings0, type TimingSample } from './test-hooks.ts';
import { notice, renderConnection } from './ui.ts';
import type { DetectorPatch, FrameResult, LocateSettings, PageToWorker, WorkerCounters, WorkerToPage } from './worker/messages.ts';

/** Detections are not sent while this many bytes wait in the socket (slow Wi-Fi): newest data matters, not old. */
const MAX_BUFFERED_BYTES = 256 * 1024;
/** Pings on joining, and their interval, ms (pingBurst). */
const CLOCK_BURST = 8;
const CLOCK_BURST_MS = 250;

export type BenchRow = { width: number; height: number; fps: number; msPerFrame: number; targets: number };

const detectorPatch = (s: CameraSettings): DetectorPatch => ({
  outerDiameterM: s.detector.outerDiameterM,
  innerDiameterM: s.detector.innerDiameterM,
  maxTargets: s.detector.maxTargets,
  track: s.detector.track,
  fullScanEvery: s.detector.fullScanEvery,
  minOuterPixels: s.detector.minOuterPixels,
  ids: { bits: s.detector.idBits, minHamming: s.detector.idMinHamming },
});
const locate = (s: CameraSettings): LocateSettings => ({
  outerDiameterM: s.detector.outerDiameterM,
  innerDiameterM: s.detector.innerDiameterM,
  pixelNoisePx: s.detector.pixelNoisePx,
});

export class Tracker {
  settings = settings0;
  capture: Capture | null = null;
  paused = false;
  /** The calibration screen is open: the detector worker stays paused whatever the hub says. */
  calibrating = false;
  calibration: CalibrationT | null = null;
  lastFrame: FrameResult | null = null;
  lastFrameAt = 0;
  /** Frames of the last 2 s: when each was processed and what it cost, ms (rates()). */
  readonly recent: { atMs: number; totalMs: number }[] = [];
  readonly worker: Worker;
  readonly hub: HubConnection;
  readonly camera: CameraStart;
  private benchResolve: ((r: BenchRow[]) => void) | null = null;
  private battery: () => Battery | undefined = () => undefined;
  private lastPingMs = NaN;
  /** The current ping burst (a new join starts another; the old one's pings are dropped). */
  private burstGen = 0;
  private lastPong: { clientSendMs: number; serverTimeMs: number; clientReceiveMs: number } | undefined;

  constructor(
    readonly join: store.JoinInfo,
    video: HTMLVideoElement,
    name: string,
  ) {
    this.worker = new Worker(new URL('./worker/detector-worker.ts', import.meta.url), { type: 'module', name: 'roundel-detector' });
    this.worker.onmessage = (ev: MessageEvent<WorkerToPage>) => this.onWorkerMessage(ev.data);
    this.worker.onerror = (ev) => {
      reportError(`worker error: ${ev.message}`);
      notice(`The detector worker failed: ${ev.message}`);
    };
    this.toWorker({ type: 'init', wasmUrl: detectorWasmUrl.href, detector: detectorPatch(this.settings), locate: locate(this.settings) });
    this.camera = new CameraStart(this, video);
    this.hub = new HubConnection({
      wsUrl: join.wsUrl,
      token: join.token,
      deviceId: hooks.deviceId,
      deviceSecret: () => store.deviceSecret(),
      saveDeviceSecret: (secret) => store.saveDeviceSecret(secret),
      slot: join.slot,
      name,
      onState: (s) => {
        hooks.connection = s.kind;
        if (s.kind === 'open') hooks.slot = s.welcome.slot ?? null;
        renderConnection(s);
      },
      onWelcome: (w) => this.onWelcome(w),
      onMessage: (m) => this.onHubMessage(m),
    });
    this.hub.start();
    void batteryMonitor().then((b) => (this.battery = b));
    setInterval(() => this.sendStatus(), 1000);
    setInterval(() => this.sendPing(), 10_000);
  }

  toWorker(m: PageToWorker, transfer: Transferable[] = []): void {
    this.worker.postMessage(m, transfer);
  }

  private onWorkerMessage(m: WorkerToPage): void {
    switch (m.type) {
      case 'ready':
        return;
      case 'counters':
        hooks.counters = m.counters;
        return;
      case 'frame':
        hooks.counters = m.counters;
        return this.onFrame(m.result, m.counters);
      case 'error':
        reportError(m.message);
        if (m.fatal) notice(`The detector could not start: ${m.message}`);
        return;
      case 'bitmapDone':
        return;
      case 'benchResult':
        this.benchResolve?.(m.results);
        this.benchResolve = null;
        return;
    }
  }

  /** The worker alone on `frames` synthetic frames at each size (no camera). */
  benchFrames(sizes: [number, number][], frames: number): Promise<BenchRow[]> {
    return new Promise((resolve) => {
      this.benchResolve = resolve;
      this.toWorker({ type: 'benchFrames', sizes, frames });
    });
  }

  private onWelcome(w: Welcome): void {
    hooks.slot = w.slot ?? null;
    // a (re)joined camera searches until the hub decides otherwise
    this.setPaused(false);
    if (w.settings) this.applySettings(w.settings);
    if (w.calibration) this.useCalibration(w.calibration, false);
    else if (this.calibration) this.hub.send({ type: 'calibration', calibration: this.calibration });
    this.sendStatus();
    this.pingBurst();
  }

  /**
   * CLOCK_BURST pings CLOCK_BURST_MS apart on joining (NTP's iburst): the hub keeps the quickest exchange's offset for
   * minutes, so one quick exchange at the start keeps this camera's capture times steady from its first frames; the
   * regular ping every 10 s follows the clocks' drift.
   */
  private pingBurst(): void {
    this.sendPing();
    const gen = ++this.burstGen;
    for (let k = 1; k <= CLOCK_BURST; k++)
      setTimeout(() => {
        if (gen === this.burstGen) this.sendPing();
      }, k * CLOCK_BURST_MS);
  }

  private onHubMessage(m: HubToCamera): void {
    switch (m.type) {
      case 'pause':
        this.setPaused(true);
        return;
      case 'resume':
        this.setPaused(false);
        return;
      case 'settings':
        this.applySettings(m.settings);
        return;
      case 'error':
        reportError(`hub: ${m.code} ${m.message}`);
        if (m.code === 'badToken' || m.code === 'unknownSlot' || m.code === 'clientTooOld' || m.code === 'serverTooOld') {
          notice(`The hub refused this camera (${m.code}): ${m.message}. Scan the slot's QR code again.`);
        }
        return;
      case 'slotAssigned':
        hooks.slot = m.slot;
        return;
      case 'pong':
        // The hub answered our ping: the next ping carries all four timestamps (SPEC.md, ping.lastPong).
        if (m.clientTimeMs === this.lastPingMs)
          this.lastPong = { clientSendMs: m.clientTimeMs, serverTimeMs: m.serverTimeMs, clientReceiveMs: Date.now() };
        return;
      case 'welcome':
      case 'ack':
        return;
    }
  }

  setPaused(p: boolean): void {
    if (p === this.paused) return;
    this.paused = p;
    hooks.paused = p;
    if (!p) {
      hooks.resumeAtMs = performance.now();
      hooks.firstFrameAfterResumeMs = null;
    }
    // the worker first, so the next frame that arrives is processed, then the camera's rate
    this.toWorker({ type: 'setPaused', paused: p || this.calibrating });
    const cap = this.capture;
    if (cap)
      void cap.setFrameRate(p ? PAUSED_FPS : this.settings.detector.maxFps).then(() => this.toWorker({ type: 'frameRate', fps: cap.fps }));
    this.sendStatus();
  }

  private applySettings(s: CameraSettings): void {
    const before = this.settings;
    this.settings = s;
    hooks.settings = s;
    store.saveSettings(s);
    this.toWorker({ type: 'settings', detector: detectorPatch(s), locate: locate(s) });
    const userRes = store.savedResolution();
    const sizeChanged =
      !userRes && (before.detector.idealWidth !== s.detector.idealWidth || before.detector.idealHeight !== s.detector.idealHeight);
    if (sizeChanged || before.detector.maxFps !== s.detector.maxFps) void this.camera.restart();
  }

  /** Keeps a calibration (storage, worker) when it fits the running camera; `upload`: tell the hub too. */
  useCalibration(c: CalibrationT, upload: boolean): void {
    store.saveCalibration(c);
    void store.storeCalibration(hooks.deviceId, c).catch(() => {});
    const capture = this.capture;
    if (capture && (c.width !== capture.width || c.height !== capture.height)) {
      const scaled = Math.abs(capture.height / c.height - capture.width / c.width) < 1e-3;
      if (!scaled) return;
    }
    this.calibration = c;
    this.toWorker({ type: 'camera', camera: c });
    if (upload) this.hub.send({ type: 'calibration', calibration: c });
  }

  private onFrame(r: FrameResult, counters: WorkerCounters): void {
    hooks.processed = counters.processed;
    hooks.lastResult = r;
    hooks.uncalibrated = r.uncalibrated;
    if (hooks.capture) hooks.capture.pixelFormat = r.pixelFormat;
    if (hooks.resumeAtMs !== null && hooks.firstFrameAfterResumeMs === null) hooks.firstFrameAfterResumeMs = performance.now();
    this.lastFrame = r;
    this.lastFrameAt = performance.now();
    const t0 = performance.now();
    let sent = false;
    if (!this.paused && this.hub.bufferedAmount < MAX_BUFFERED_BYTES) {
      const msg: Detections = {
        type: 'detections',
        frameId: r.frameId,
        captureTimeMs: r.captureTimeMs,
        frameWidth: r.width,
        frameHeight: r.height,
        processingMs: r.timings.totalMs,
        targets: r.targets,
      };
      sent = this.hub.send(msg);
      if (sent) hooks.detectionsSent++;
    }
    const sample: TimingSample = { ...r.timings, sendMs: sent ? performance.now() - t0 : 0, frameId: r.frameId, atMs: t0 };
    hooks.lastTimings = sample;
    hooks.timings.push(sample);
    if (hooks.timings.length > 600) hooks.timings.shift();
    this.recent.push({ atMs: t0, totalMs: r.timings.totalMs + sample.sendMs });
    const newState = this.paused ? 'paused' : r.targets.length > 0 ? 'active' : 'searching';
    if (newState !== hooks.state) {
      hooks.state = newState;
      this.sendStatus();
    }
  }

  /** Frame rate and median cost per frame over the last 2 s. */
  rates(): { fps: number; msPerFrame: number } {
    const recent = this.recent;
    const now = performance.now();
    while (recent.length && recent[0].atMs < now - 2000) recent.shift();
    if (recent.length < 2) return { fps: 0, msPerFrame: recent[0]?.totalMs ?? 0 };
    const span = (recent[recent.length - 1].atMs - recent[0].atMs) / 1000;
    // median: one slow frame (GC, a full scan) should not hide what a frame usually costs
    const ms = recent.map((x) => x.totalMs).sort((a, b) => a - b)[recent.length >> 1];
    return { fps: span > 0 ? (recent.length - 1) / span : 0, msPerFrame: ms };
  }

  private sendStatus(): void {
    if (this.paused) hooks.state = 'paused';
    else if (hooks.state === 'paused') hooks.state = 'searching';
    const { fps, msPerFrame } = this.rates();
    hooks.battery = this.battery();
    const capture = this.capture,
      detector = this.settings.detector;
    this.hub.send({
      type: 'status',
      state: hooks.state,
      fps: this.paused ? 0 : fps,
      msPerFrame,
      resolution: { width: capture?.width ?? detector.idealWidth, height: capture?.height ?? detector.idealHeight },
      ...(hooks.battery ? { battery: hooks.battery } : {}),
    });
  }

  private sendPing(): void {
    this.lastPingMs = Date.now();
    const lastPong = this.lastPong;
    this.lastPong = undefined; // each exchange is sent once
    this.hub.send(lastPong ? { type: 'ping', clientTimeMs: this.lastPingMs, lastPong } : { type: 'ping', clientTimeMs: this.lastPingMs });
  }
}
