// The phone page: join the hub, run the camera into the detector worker, send detections, show the tracking screen.
import './style.css';
import { detectorWasmUrl } from '@roundel/detector';
import {
  DEFAULT_DETECTOR_SETTINGS,
  DEFAULT_HANDOFF_SETTINGS,
  type Battery,
  type CameraSettings,
  type Calibration as CalibrationT,
  type Detections,
  type HubToCamera,
  type Welcome,
} from '@roundel/protocol';
import { startCapture, type Capture } from './capture.ts';
import { HubConnection, type ConnectionState } from './hub-connection.ts';
import { drawOverlay } from './overlay.ts';
import { batteryMonitor, keepScreenOn } from './power.ts';
import * as store from './storage.ts';
import { parseJoinInput } from './join.ts';
import { levelText, watchLevel } from './level.ts';
import { newCalibrationHooks, openCalibration, type CalibrationHooks } from './calibration-screen.ts';
import { CALIBRATION_FILE_TYPES, CALIBRATION_FORMATS, exportCalibrationFile, importCalibrationText } from './calibration-file.ts';
import type { DetectorPatch, FrameResult, FrameTimings, LocateSettings, PageToWorker, WorkerCounters, WorkerToPage } from './worker/messages.ts';

/** Frame rate asked for while the hub has this camera paused, fps (saves battery; resume restores the full rate). */
const PAUSED_FPS = 5;
/** Detections are not sent while this many bytes wait in the socket (slow Wi-Fi): newest data matters, not old. */
const MAX_BUFFERED_BYTES = 256 * 1024;

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

interface TimingSample extends FrameTimings { sendMs: number; frameId: number; atMs: number }

/** Test and debugging hooks (window.__roundel). */
interface RoundelHooks {
  deviceId: string;
  connection: ConnectionState['kind'];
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

const settings0: CameraSettings = store.savedSettings() ?? { detector: { ...DEFAULT_DETECTOR_SETTINGS }, handoff: { ...DEFAULT_HANDOFF_SETTINGS } };
const hooks: RoundelHooks = {
  deviceId: store.deviceId(),
  connection: 'connecting',
  slot: null,
  state: 'searching',
  paused: false,
  counters: { framesRead: 0, processed: 0, skippedStale: 0, skippedPaused: 0, sourceDropped: 0, paused: false },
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

/** How long one camera start may take before it counts as failed, and the waits before each retry. */
const CAMERA_START_TIMEOUT_MS = 10_000;
const CAMERA_START_DELAYS_MS = [500, 1500, 3000, 6000];

/** `p`, or a TimeoutError after `ms` (then `onLate` runs, so the caller can release what `p` still delivers). */
function withTimeout<T>(p: Promise<T>, ms: number, onLate: () => void): Promise<T> {
  return new Promise<T>((resolve, reject) => {
    const t = setTimeout(() => {
      onLate();
      reject(Object.assign(new Error(`no camera after ${ms / 1000} s`), { name: 'TimeoutError' }));
    }, ms);
    p.then((v) => { clearTimeout(t); resolve(v); }, (e: unknown) => { clearTimeout(t); reject(e); });
  });
}

function reportError(text: string): void {
  hooks.errors.push(text);
  if (hooks.errors.length > 50) hooks.errors.shift();
  console.warn(text);
}

// ---------------------------------------------------------------- join

const join = parseJoinInput(location.href, location) ?? store.lastJoin();
if (!join) showJoinForm();
else {
  store.saveJoin(join);
  void startTracking(join);
}

function showJoinForm(): void {
  $('join').hidden = false;
  $('join-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const url = ($('join-url') as HTMLInputElement).value.trim();
    const token = ($('join-token') as HTMLInputElement).value.trim();
    const target = joinTarget(url, token);
    if (!target) {
      const err = $('join-error');
      err.hidden = false;
      err.textContent = 'That is neither a join link (…/camera/?slot=…&token=…) nor a hub address with a token.';
      return;
    }
    location.href = target;
  });
}

/** The page URL to open for a pasted join link, or a hub address plus a token. */
function joinTarget(input: string, token: string): string | null {
  let text = input;
  if (!/^https?:\/\//i.test(text)) text = `https://${text}`;
  let u: URL;
  try {
    u = new URL(text);
  } catch {
    return null;
  }
  if (u.searchParams.get('token')) return u.href;
  if (!token) return null;
  return `https://${u.host}/camera/?token=${encodeURIComponent(token)}`;
}

// ---------------------------------------------------------------- tracking

async function startTracking(j: store.JoinInfo): Promise<void> {
  $('track').hidden = false;
  let settings = settings0;
  let capture: Capture | null = null;
  let paused = false;
  /** The calibration screen is open: the detector worker stays paused whatever the hub says. */
  let calibrating = false;
  let calibration: CalibrationT | null = null;
  let lastFrame: FrameResult | null = null;
  let lastFrameAt = 0;
  const recent: { atMs: number; totalMs: number }[] = [];

  const worker = new Worker(new URL('./worker/detector-worker.ts', import.meta.url), { type: 'module', name: 'roundel-detector' });
  const toWorker = (m: PageToWorker, transfer: Transferable[] = []) => worker.postMessage(m, transfer);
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

  worker.onmessage = (ev: MessageEvent<WorkerToPage>) => {
    const m = ev.data;
    switch (m.type) {
      case 'ready':
        return;
      case 'counters':
        hooks.counters = m.counters;
        return;
      case 'frame':
        hooks.counters = m.counters;
        return onFrame(m.result, m.counters);
      case 'error':
        reportError(m.message);
        if (m.fatal) notice(`The detector could not start: ${m.message}`);
        return;
      case 'bitmapDone':
        return;
      case 'benchResult':
        benchResolve?.(m.results);
        benchResolve = null;
        return;
    }
  };
  let benchResolve: ((r: { width: number; height: number; fps: number; msPerFrame: number; targets: number }[]) => void) | null = null;
  worker.onerror = (ev) => {
    reportError(`worker error: ${ev.message}`);
    notice(`The detector worker failed: ${ev.message}`);
  };
  toWorker({ type: 'init', wasmUrl: detectorWasmUrl.href, detector: detectorPatch(settings), locate: locate(settings) });

  // ---- hub link
  const hub = new HubConnection({
    wsUrl: j.wsUrl,
    token: j.token,
    deviceId: hooks.deviceId,
    deviceSecret: () => store.deviceSecret(),
    saveDeviceSecret: (secret) => store.saveDeviceSecret(secret),
    slot: j.slot,
    name: deviceName(),
    onState: (s) => {
      hooks.connection = s.kind;
      if (s.kind === 'open') hooks.slot = s.slot;
      renderConnection(s);
    },
    onWelcome: (w: Welcome) => {
      hooks.slot = w.slot ?? null;
      // a (re)joined camera searches until the hub decides otherwise
      setPaused(false);
      if (w.settings) applySettings(w.settings);
      if (w.calibration) useCalibration(w.calibration, false);
      else if (calibration) hub.send({ type: 'calibration', calibration });
      sendStatus();
      sendPing();
    },
    onMessage: (m: HubToCamera) => onHubMessage(m),
  });
  hub.start();

  function onHubMessage(m: HubToCamera): void {
    switch (m.type) {
      case 'pause':
        setPaused(true);
        return;
      case 'resume':
        setPaused(false);
        return;
      case 'settings':
        applySettings(m.settings);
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
        if (m.clientTimeMs === lastPingMs) lastPong = { clientSendMs: m.clientTimeMs, serverTimeMs: m.serverTimeMs, clientReceiveMs: Date.now() };
        return;
      case 'welcome':
      case 'ack':
        return;
    }
  }

  function setPaused(p: boolean): void {
    if (p === paused) return;
    paused = p;
    hooks.paused = p;
    if (!p) {
      hooks.resumeAtMs = performance.now();
      hooks.firstFrameAfterResumeMs = null;
    }
    // the worker first, so the next frame that arrives is processed, then the camera's rate
    toWorker({ type: 'setPaused', paused: p || calibrating });
    const cap = capture;
    if (cap) void cap.setFrameRate(p ? PAUSED_FPS : settings.detector.maxFps).then(() => toWorker({ type: 'frameRate', fps: cap.fps }));
    sendStatus();
  }

  function applySettings(s: CameraSettings): void {
    const before = settings;
    settings = s;
    hooks.settings = s;
    store.saveSettings(s);
    toWorker({ type: 'settings', detector: detectorPatch(s), locate: locate(s) });
    const userRes = store.savedResolution();
    const sizeChanged = !userRes && (before.detector.idealWidth !== s.detector.idealWidth || before.detector.idealHeight !== s.detector.idealHeight);
    if (sizeChanged || before.detector.maxFps !== s.detector.maxFps) void restartCapture();
  }

  function useCalibration(c: CalibrationT, upload: boolean): void {
    store.saveCalibration(c);
    void store.storeCalibration(hooks.deviceId, c).catch(() => {});
    if (capture && (c.width !== capture.width || c.height !== capture.height)) {
      const scaled = Math.abs(capture.height / c.height - capture.width / c.width) < 1e-3;
      if (!scaled) return;
    }
    calibration = c;
    toWorker({ type: 'camera', camera: c });
    if (upload) hub.send({ type: 'calibration', calibration: c });
  }

  // ---- frames
  function onFrame(r: FrameResult, counters: WorkerCounters): void {
    hooks.processed = counters.processed;
    hooks.lastResult = r;
    hooks.uncalibrated = r.uncalibrated;
    if (hooks.capture) hooks.capture.pixelFormat = r.pixelFormat;
    if (hooks.resumeAtMs !== null && hooks.firstFrameAfterResumeMs === null) hooks.firstFrameAfterResumeMs = performance.now();
    lastFrame = r;
    lastFrameAt = performance.now();
    const t0 = performance.now();
    let sent = false;
    if (!paused && hub.bufferedAmount < MAX_BUFFERED_BYTES) {
      const msg: Detections = {
        type: 'detections',
        frameId: r.frameId,
        captureTimeMs: r.captureTimeMs,
        frameWidth: r.width,
        frameHeight: r.height,
        processingMs: r.timings.totalMs,
        targets: r.targets,
      };
      sent = hub.send(msg);
      if (sent) hooks.detectionsSent++;
    }
    const sample: TimingSample = { ...r.timings, sendMs: sent ? performance.now() - t0 : 0, frameId: r.frameId, atMs: t0 };
    hooks.lastTimings = sample;
    hooks.timings.push(sample);
    if (hooks.timings.length > 600) hooks.timings.shift();
    recent.push({ atMs: t0, totalMs: r.timings.totalMs + sample.sendMs });
    const newState = paused ? 'paused' : r.targets.length > 0 ? 'active' : 'searching';
    if (newState !== hooks.state) {
      hooks.state = newState;
      sendStatus();
    }
  }

  function rates(): { fps: number; msPerFrame: number } {
    const now = performance.now();
    while (recent.length && recent[0].atMs < now - 2000) recent.shift();
    if (recent.length < 2) return { fps: 0, msPerFrame: recent[0]?.totalMs ?? 0 };
    const span = (recent[recent.length - 1].atMs - recent[0].atMs) / 1000;
    // median: one slow frame (GC, a full scan) should not hide what a frame usually costs
    const ms = recent.map((x) => x.totalMs).sort((a, b) => a - b)[recent.length >> 1];
    return { fps: span > 0 ? (recent.length - 1) / span : 0, msPerFrame: ms };
  }

  let battery: () => Battery | undefined = () => undefined;
  void batteryMonitor().then((b) => (battery = b));

  function sendStatus(): void {
    if (paused) hooks.state = 'paused';
    else if (hooks.state === 'paused') hooks.state = 'searching';
    const { fps, msPerFrame } = rates();
    hooks.battery = battery();
    hub.send({
      type: 'status',
      state: hooks.state,
      fps: paused ? 0 : fps,
      msPerFrame,
      resolution: { width: capture?.width ?? settings.detector.idealWidth, height: capture?.height ?? settings.detector.idealHeight },
      ...(hooks.battery ? { battery: hooks.battery } : {}),
    });
  }
  setInterval(sendStatus, 1000);
  let lastPingMs = NaN;
  let lastPong: { clientSendMs: number; serverTimeMs: number; clientReceiveMs: number } | undefined;
  function sendPing(): void {
    lastPingMs = Date.now();
    hub.send(lastPong ? { type: 'ping', clientTimeMs: lastPingMs, lastPong } : { type: 'ping', clientTimeMs: lastPingMs });
  }
  setInterval(sendPing, 10_000);

  // ---- camera
  const video = $<HTMLVideoElement>('preview');
  // Restarts are serialised: a request made while one runs is folded into one more restart after it (settings may have
  // changed again meanwhile). A start that fails or hangs (camera busy, a slow device) is retried with a back-off.
  let restarting: Promise<void> | null = null;
  let restartAgain = false;
  async function restartCapture(): Promise<void> {
    if (restarting) {
      restartAgain = true;
      return restarting;
    }
    restarting = (async () => {
      do {
        restartAgain = false;
        await openCamera();
      } while (restartAgain);
    })();
    try {
      await restarting;
    } finally {
      restarting = null;
    }
  }
  async function openCamera(): Promise<void> {
    capture?.stop();
    capture = null;
    const res = store.savedResolution() ?? { width: settings.detector.idealWidth, height: settings.detector.idealHeight };
    const forceBitmap = new URLSearchParams(location.search).get('path') === 'bitmap';
    for (let attempt = 0; ; attempt++) {
      try {
        const started = startCapture({ width: res.width, height: res.height, fps: settings.detector.maxFps }, video, worker, { forceBitmap });
        const cap = await withTimeout(started, CAMERA_START_TIMEOUT_MS, () => {
          // a start that returns after we gave up must not keep the camera open
          void started.then((late) => late.stop(), () => {});
        });
        capture = cap;
        if (paused) await cap.setFrameRate(PAUSED_FPS);
        hooks.capture = { width: cap.width, height: cap.height, fps: cap.fps, path: cap.path, pixelFormat: '' };
        toWorker({ type: 'frameRate', fps: cap.fps });
        const cal = store.savedCalibration(cap.width, cap.height) ?? (await store.loadCalibration(hooks.deviceId, cap.width, cap.height)) ?? calibration;
        if (cal) useCalibration(cal, false);
        else toWorker({ type: 'camera', camera: null });
        hideNotice();
        return;
      } catch (err) {
        const text = err instanceof Error ? `${err.name}: ${err.message}` : String(err);
        const retryable = !(err instanceof Error && (err.name === 'NotAllowedError' || err.name === 'SecurityError' || err.name === 'OverconstrainedError'));
        reportError(`camera (attempt ${attempt + 1}): ${text}`);
        if (!retryable || attempt + 1 >= CAMERA_START_DELAYS_MS.length) {
          notice(`The camera did not start (${text}). Allow camera access for this page, then reload.`);
          return;
        }
        notice(`The camera did not start (${text}); trying again…`);
        await new Promise((r) => setTimeout(r, CAMERA_START_DELAYS_MS[attempt]));
        if (restartAgain) return; // newer settings arrived: the next restart opens the camera with them
      }
    }
  }
  await restartCapture();

  // ---- calibration screen (its own worker; tracking is paused locally while it is open)
  let closeCalibration: (() => void) | null = null;
  function startCalibration(): void {
    const cap = capture;
    if (closeCalibration) return;
    if (!cap) return notice('The camera is not running.', 3000);
    $('menu').hidden = true;
    calibrating = true;
    toWorker({ type: 'setPaused', paused: true });
    $('overlay').hidden = true;
    $('track').classList.add('calibrating');
    closeCalibration = openCalibration({
      track: cap.track,
      width: cap.width,
      height: cap.height,
      onCalibrated: async (c) => {
        await store.storeCalibration(hooks.deviceId, c).catch((err: unknown) => reportError(`IndexedDB: ${String(err)}`));
        useCalibration(c, true);
      },
      onClose: () => {
        closeCalibration = null;
        calibrating = false;
        $('overlay').hidden = false;
        $('track').classList.remove('calibrating');
        toWorker({ type: 'setPaused', paused });
      },
    }, hooks.calibration);
  }
  $('cal-open').addEventListener('click', startCalibration);
  if (new URLSearchParams(location.search).get('calibrate') === '1') startCalibration();

  let releaseWakeLock = keepScreenOn((held) => (hooks.wakeLock = held));
  window.addEventListener('pagehide', () => {
    releaseWakeLock();
    releaseWakeLock = () => {};
  });

  // ---- menu
  const resSel = $<HTMLSelectElement>('resolution');
  const userRes = store.savedResolution();
  resSel.value = userRes ? `${userRes.width}x${userRes.height}` : 'hub';
  resSel.addEventListener('change', () => {
    const v = resSel.value;
    const m = /^(\d+)x(\d+)$/.exec(v);
    store.saveResolution(m ? { width: Number(m[1]), height: Number(m[2]) } : null);
    void restartCapture();
  });
  $('menu-button').addEventListener('click', () => {
    $('menu').hidden = false;
    $('menu-info').textContent = `device ${hooks.deviceId} · ${capture ? `${capture.width}×${capture.height} @ ${capture.fps.toFixed(0)} fps via ${capture.path}` : 'no camera'} · ${calibration ? `calibrated (RMS ${calibration.rms.toFixed(3)} px, ${calibration.views} views)` : 'uncalibrated (default 60° lens model)'} · wake lock ${hooks.wakeLock ? 'on' : 'off'}${hooks.battery ? ` · battery ${(hooks.battery.level * 100).toFixed(0)}%${hooks.battery.charging ? ' charging' : ''}` : ''}`;
  });
  $('menu-close').addEventListener('click', () => ($('menu').hidden = true));
  $('reconnect').addEventListener('click', () => hub.reconnectNow());
  $('bench-button').addEventListener('click', () => void deviceReport());
  $('overlap-button').addEventListener('click', () => {
    const el = $('overlap');
    el.hidden = !el.hidden;
    hooks.overlap = el.hidden ? null : { left: false, right: false, top: false, bottom: false };
    $('menu').hidden = true;
  });
  let stopLevel: (() => void) | null = null;
  $('level-button').addEventListener('click', async () => {
    const el = $('level');
    if (stopLevel) {
      stopLevel();
      stopLevel = null;
      el.hidden = true;
      return;
    }
    stopLevel = await watchLevel((t) => {
      const l = levelText(t);
      el.hidden = false;
      el.textContent = l.text;
      el.className = l.level ? 'level ok' : 'level';
    });
    if (!stopLevel) notice('This browser gives no orientation sensor to the page.', 3000);
  });
  $('cal-import').addEventListener('click', () => $<HTMLInputElement>('cal-file').click());
  $<HTMLInputElement>('cal-file').addEventListener('change', async (ev) => {
    const input = ev.target as HTMLInputElement;
    const file = input.files?.[0];
    if (!file) return;
    const r = importCalibrationText(await file.text(), capture ? { width: capture.width, height: capture.height } : null, new Date().toISOString());
    input.value = '';
    hooks.calibrationImports.push(r.ok ? { ok: true, format: r.format, width: r.calibration.width, height: r.calibration.height } : { ok: false, message: r.message });
    if (!r.ok) return notice(`Not a usable calibration file: ${r.message}`, 8000);
    useCalibration(r.calibration, true);
    notice(`${CALIBRATION_FILE_TYPES[r.format].label} calibration for ${r.calibration.width}×${r.calibration.height} imported (${r.rmsKnown ? `RMS ${r.calibration.rms.toFixed(3)} px` : 'the file gives no RMS'}).`, 3000);
  });
  $('cal-export').addEventListener('click', () => {
    if (!calibration) return notice('No calibration on this phone yet.', 3000);
    const f = exportCalibrationFile(calibration, $<HTMLSelectElement>('cal-export-format').value as (typeof CALIBRATION_FORMATS)[number]);
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([f.text], { type: f.mime }));
    a.download = f.name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  });

  /** Device report: fps and ms per frame at each resolution the camera gives, sent to the hub as `deviceReport`. */
  let benchmarking = false;
  async function deviceReport(): Promise<void> {
    if (benchmarking) return;
    if (paused) return notice('The hub has paused this camera; measure while it is searching or active.', 4000);
    benchmarking = true;
    $('menu').hidden = true;
    const userRes = store.savedResolution();
    const results: { width: number; height: number; fps: number; msPerFrame: number }[] = [];
    try {
      for (const [w, h] of [[640, 480], [1280, 720], [1920, 1080]]) {
        notice(`Measuring ${w}×${h}…`);
        store.saveResolution({ width: w, height: h });
        await restartCapture();
        const cap = capture as Capture | null;
        if (!cap || results.some((r) => r.width === cap.width && r.height === cap.height)) continue;
        await new Promise((r) => setTimeout(r, 1000));
        recent.length = 0;
        await new Promise((r) => setTimeout(r, 3000));
        results.push({ width: cap.width, height: cap.height, ...rates() });
      }
    } finally {
      store.saveResolution(userRes);
      await restartCapture();
      benchmarking = false;
    }
    hooks.deviceReport = results;
    hub.send({ type: 'deviceReport', results, userAgent: navigator.userAgent.slice(0, 480) });
    // recorded frames: the worker alone on synthetic frames (5 rings) at every size, without the camera's own cost
    notice('Measuring the detector on recorded frames…');
    const frames = await new Promise<{ width: number; height: number; fps: number; msPerFrame: number; targets: number }[]>((resolve) => {
      benchResolve = resolve;
      toWorker({ type: 'benchFrames', sizes: [[640, 480], [1280, 720], [1920, 1080]], frames: 30 });
    });
    hooks.deviceReportFrames = frames;
    // the protocol has no source field yet: the user agent says which mode the rows are from
    hub.send({ type: 'deviceReport', results: frames.map(({ width, height, fps, msPerFrame }) => ({ width, height, fps, msPerFrame })), userAgent: `${navigator.userAgent.slice(0, 480)} [recorded frames]` });
    const fmt = (r: { width: number; height: number; fps: number; msPerFrame: number }) => `${r.width}×${r.height}: ${r.fps.toFixed(1)} fps, ${r.msPerFrame.toFixed(1)} ms/frame`;
    notice(`Camera: ${results.map(fmt).join(' · ')}. Recorded frames: ${frames.map(fmt).join(' · ')} — sent to the hub.`, 10000);
  }

  // ---- screen
  const canvas = $<HTMLCanvasElement>('overlay');
  const where = $('where'), stateEl = $('state'), perf = $('perf'), list = $('targets');
  // tap the list to fold it to a count when it covers markers
  let listCollapsed = false;
  list.addEventListener('click', () => (listCollapsed = !listCollapsed));
  /** Redraws only when something changed: a new result, pause/resume, settings, or the data going stale. */
  let drawnKey = '';
  function render(): void {
    const stale = paused || performance.now() - lastFrameAt > 500;
    const size = lastFrame ?? capture;
    const key = `${lastFrame?.frameId ?? -1}|${stale}|${settings.handoff.edgeThreshold}|${canvas.clientWidth}x${canvas.clientHeight}|${size?.width}`;
    if (size && key !== drawnKey) {
      drawnKey = key;
      drawOverlay(canvas, {
        width: size.width,
        height: size.height,
        targets: lastFrame && !(stale && !paused) ? lastFrame.targets : [],
        edgeThreshold: settings.handoff.edgeThreshold,
        stale,
      });
    }
    requestAnimationFrame(render);
  }
  requestAnimationFrame(render);

  setInterval(() => {
    if (hub.state.kind === 'waiting') renderConnection(hub.state);
    const state = paused ? 'paused' : hooks.state;
    stateEl.textContent = state.toUpperCase();
    stateEl.className = `state state-${state}`;
    const { fps, msPerFrame } = rates();
    const t = hooks.lastTimings;
    perf.textContent = paused
      ? `paused · ${capture?.width ?? '–'}×${capture?.height ?? '–'}`
      : `${fps.toFixed(1)} fps · ${msPerFrame.toFixed(1)} ms` + (t ? ` (${t.grabMs.toFixed(1)}+${t.detectMs.toFixed(1)}+${t.locateMs.toFixed(1)})` : '');
    where.textContent = `${j.hubLabel} · slot ${hooks.slot ?? j.slot ?? '?'}${hooks.uncalibrated ? ' · uncalibrated' : ''}`;
    const targets = paused ? [] : lastFrame?.targets ?? [];
    if (hooks.overlap && lastFrame) updateOverlap(lastFrame, performance.now() - lastFrameAt > 500 ? [] : lastFrame.targets);
    if (listCollapsed) {
      const li = document.createElement('li');
      li.textContent = targets.length ? `${targets.length} target${targets.length > 1 ? 's' : ''} ▸` : '';
      list.replaceChildren(...(targets.length ? [li] : []));
      return;
    }
    list.replaceChildren(...targets.slice(0, 6).map((tg, i) => {
      const li = document.createElement('li');
      const p = tg.positionCam;
      li.textContent = `#${tg.id ?? i}  ` + (p ? `x ${p[0].toFixed(3)}  y ${p[1].toFixed(3)}  z ${p[2].toFixed(3)} m` : `u ${tg.u.toFixed(1)} v ${tg.v.toFixed(1)}`);
      return li;
    }));
  }, 250);

  /** Per edge: a marker fully inside the frame (all its edge distances >= 1 px) and within the near-edge band of that edge. */
  function updateOverlap(f: FrameResult, targets: FrameResult['targets']): void {
    const band = Math.max(settings.handoff.edgeThreshold, 0.25);
    const whole = targets.filter((t) => Math.min(t.edgeDistances.left, t.edgeDistances.right, t.edgeDistances.top, t.edgeDistances.bottom) >= 1);
    const near = (e: 'left' | 'right' | 'top' | 'bottom') => whole.some((t) => t.edgeDistances[e] <= band * (e === 'left' || e === 'right' ? f.width : f.height));
    const o = { left: near('left'), right: near('right'), top: near('top'), bottom: near('bottom') };
    hooks.overlap = o;
    for (const e of ['left', 'right', 'top', 'bottom'] as const) {
      const el = $(`ov-${e}`);
      el.className = `ov ov-${e}${o[e] ? ' ok' : ''}`;
      el.textContent = o[e] ? `✓ marker whole near ${e} edge` : `no whole marker near ${e} edge`;
    }
  }
}

// ---------------------------------------------------------------- small UI helpers

let noticeTimer: ReturnType<typeof setTimeout> | null = null;
function notice(text: string, hideAfterMs = 0): void {
  const el = $('notice');
  el.hidden = false;
  el.textContent = text;
  if (noticeTimer) clearTimeout(noticeTimer);
  if (hideAfterMs > 0) noticeTimer = setTimeout(hideNotice, hideAfterMs);
}
function hideNotice(): void {
  $('notice').hidden = true;
}

function renderConnection(s: ConnectionState): void {
  const el = $('conn');
  el.className = `pill ${s.kind}`;
  if (s.kind === 'open') el.textContent = 'connected';
  else if (s.kind === 'connecting') el.textContent = s.attempt ? `reconnecting (try ${s.attempt + 1})` : 'connecting…';
  else if (s.kind === 'waiting') el.textContent = `hub unreachable · retry in ${Math.max(0, Math.round((s.retryAtMs - Date.now()) / 1000))} s`;
  else el.textContent = `refused: ${s.code}`;
  if (s.kind === 'refused') notice(`The hub refused this camera (${s.code}): ${s.message}`);
}

function deviceName(): string {
  const ua = navigator.userAgent;
  const m = /\(([^;)]+);?[^)]*\)/.exec(ua);
  return (m?.[1] ?? 'browser').slice(0, 60);
}

// ---------------------------------------------------------------- offline install (only where the hub's certificate is trusted)

// MODE, not PROD: PROD follows NODE_ENV, which test runners set to 'test' around `vite build`
if ('serviceWorker' in navigator && import.meta.env.MODE === 'production') {
  navigator.serviceWorker.register(`${import.meta.env.BASE_URL}sw.js`, { scope: import.meta.env.BASE_URL }).catch((err: unknown) => {
    // Chromium refuses service workers on a certificate the phone does not trust; everything else still works online
    reportError(`service worker not registered: ${String(err)}`);
    const el = $('menu-info');
    if (el) el.dataset.trust = 'untrusted';
    if (join) notice('Works online. To install this app and use it offline, trust the hub’s certificate: open Settings ⚙ → “Trust this hub”.', 8000);
  });
}
