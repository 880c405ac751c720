// Calibration screen: live sheet detection over the preview, auto-captured views, coverage, compute, verdict, save + upload.
import { detectorWasmUrl } from '@roundel/detector';
import type { Calibration } from '@roundel/protocol';
import opencvUrl from '@techstark/opencv-js/dist/opencv.js?url';
import { bitmapPump } from './capture.ts';
import { clearOverlay } from './overlay.ts';
import type { CalCoverage, CalResult, CalViewSummary, CalWorkerToPage, PageToCalWorker } from './worker/messages.ts';

/** Views after which the solve starts by itself. */
export const AUTO_COMPUTE_VIEWS = 15;
/** Verdict "good": RMS below this, px, and the coverage complete. */
export const GOOD_RMS_PX = 0.5;

export interface CalibrationContext {
  track: MediaStreamTrack;
  width: number;
  height: number;
  /** Called with a good (or accepted) calibration: save on the phone, use it, upload it. */
  onCalibrated(c: Calibration): Promise<void>;
  onClose(): void;
}

/** Test hooks: window.__roundel.calibration. */
export interface CalibrationHooks {
  open: boolean;
  frames: number;
  found: boolean;
  reason: string;
  views: number;
  coverage: CalCoverage | null;
  computing: boolean;
  result: CalResult | null;
  verdict: 'good' | 'needsMoreViews' | null;
  saved: boolean;
  errors: string[];
  /** Frames per outcome: found / captured / each skip reason / each rejection code. */
  outcomes: Record<string, number>;
  /** Last estimated blur of a found grid, px. */
  blurPx: number | null;
}

export function newCalibrationHooks(): CalibrationHooks {
  return {
    open: false,
    frames: 0,
    found: false,
    reason: '',
    views: 0,
    coverage: null,
    computing: false,
    result: null,
    verdict: null,
    saved: false,
    errors: [],
    outcomes: {},
    blurPx: null,
  };
}

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const SKIP_TEXT: Record<string, string> = {
  blurred: '· too blurred: hold still',
  moving: '· hold still…',
  samePose: '· pose already captured: move or tilt',
};

type ProcessorCtor = new (init: { track: MediaStreamTrack; maxBufferSize?: number }) => { readable: ReadableStream<VideoFrame> };

/** Opens the calibration screen on the running camera; returns a function that closes it. */
export function openCalibration(ctx: CalibrationContext, hooks: CalibrationHooks): () => void {
  Object.assign(hooks, newCalibrationHooks(), { open: true });
  const section = $('calib'),
    canvas = $<HTMLCanvasElement>('cal-canvas');
  const statusEl = $('cal-status'),
    countEl = $('cal-count'),
    hintEl = $('cal-hint'),
    resultEl = $('cal-result');
  const computeBtn = $<HTMLButtonElement>('cal-compute'),
    useBtn = $<HTMLButtonElement>('cal-use');
  section.hidden = false;
  canvas.hidden = false;
  resultEl.hidden = true;
  useBtn.hidden = true;

  const worker = new Worker(new URL('./worker/calibration-worker.ts', import.meta.url), { type: 'module', name: 'roundel-calibration' });
  const toWorker = (m: PageToCalWorker, transfer: Transferable[] = []) => worker.postMessage(m, transfer);
  toWorker({
    type: 'init',
    wasmUrl: detectorWasmUrl.href,
    opencvUrl: new URL(opencvUrl, location.href).href,
    grid: { cols: 4, rows: 11, spacingM: 0.02 },
    maxBlurPx: 1.6,
  });

  // a second sink on a clone of the camera track, so tracking's stream stays untouched
  const track = ctx.track.clone();
  const Processor = (globalThis as unknown as { MediaStreamTrackProcessor?: ProcessorCtor }).MediaStreamTrackProcessor;
  let stopPump = () => {};
  const video = document.createElement('video');
  if (Processor) {
    const p = new Processor({ track, maxBufferSize: 2 });
    toWorker({ type: 'stream', readable: p.readable }, [p.readable as unknown as Transferable]);
  } else {
    video.muted = true;
    video.playsInline = true;
    video.srcObject = new MediaStream([track]);
    void video.play().catch(() => {});
    stopPump = bitmapPump(video, worker);
  }

  let lastGrid: Extract<CalWorkerToPage, { type: 'grid' }> | null = null;
  let autoComputedAt = 0;
  let pending: Calibration | null = null;

  worker.onmessage = (ev: MessageEvent<CalWorkerToPage>) => {
    const m = ev.data;
    switch (m.type) {
      case 'grid': {
        lastGrid = m;
        hooks.frames++;
        hooks.found = m.ok;
        hooks.reason = m.reason;
        hooks.views = m.views.length;
        hooks.coverage = m.coverage;
        hooks.blurPx = m.blurPx;
        const key = m.ok ? (m.captured ? 'captured' : m.skip || 'found') : m.code;
        hooks.outcomes[key] = (hooks.outcomes[key] ?? 0) + 1;
        render(m);
        if (m.views.length >= AUTO_COMPUTE_VIEWS && autoComputedAt === 0 && !hooks.computing) {
          autoComputedAt = m.views.length;
          compute();
        }
        return;
      }
      case 'computing':
        hooks.computing = true;
        computeBtn.disabled = true;
        computeBtn.textContent = 'Computing…';
        return;
      case 'result':
        hooks.computing = false;
        computeBtn.disabled = false;
        computeBtn.textContent = 'Compute';
        hooks.result = m.result;
        void showResult(m.result);
        return;
      case 'error':
        hooks.errors.push(m.message);
        hooks.computing = false;
        computeBtn.disabled = false;
        computeBtn.textContent = 'Compute';
        hintEl.textContent = m.message;
        return;
      case 'ready':
      case 'bitmapDone':
        return;
    }
  };
  worker.onerror = (ev) => {
    hooks.errors.push(`calibration worker: ${ev.message}`);
    hintEl.textContent = `The calibration worker failed: ${ev.message}`;
  };

  function compute(): void {
    toWorker({ type: 'compute' });
  }

  async function showResult(r: CalResult): Promise<void> {
    const cov = lastGrid?.coverage;
    const good = r.rms < GOOD_RMS_PX && !!cov?.complete;
    hooks.verdict = good ? 'good' : 'needsMoreViews';
    const c = r.camera;
    const cal: Calibration = {
      width: c.width,
      height: c.height,
      fx: c.fx,
      fy: c.fy,
      cx: c.cx,
      cy: c.cy,
      k1: c.k1,
      k2: c.k2,
      p1: c.p1,
      p2: c.p2,
      k3: c.k3,
      rms: r.rms,
      views: r.viewsUsed,
      createdAt: new Date().toISOString(),
    };
    const lines = [
      `RMS ${r.rms.toFixed(3)} px from ${r.viewsUsed} views${r.dropped.length ? ` (${r.dropped.length} dropped as outliers)` : ''}`,
      `fx ${c.fx.toFixed(1)} ± ${r.std.fx.toFixed(1)} · fy ${c.fy.toFixed(1)} ± ${r.std.fy.toFixed(1)} · centre ${c.cx.toFixed(1)}, ${c.cy.toFixed(1)} · k1 ${c.k1.toFixed(3)} k2 ${c.k2.toFixed(3)}`,
    ];
    resultEl.hidden = false;
    resultEl.className = `cal-result ${good ? 'good' : 'more'}`;
    if (good) {
      await ctx.onCalibrated(cal);
      hooks.saved = true;
      resultEl.replaceChildren(...[`GOOD ✓ — saved on this phone for ${c.width}×${c.height} and sent to the hub`, ...lines].map(para));
    } else {
      pending = cal;
      useBtn.hidden = false;
      const why =
        r.rms >= GOOD_RMS_PX
          ? `RMS ${r.rms.toFixed(2)} px is above ${GOOD_RMS_PX} px (blurred or bent sheet?)`
          : `coverage: ${(cov?.missing ?? []).join('; ')}`;
      resultEl.replaceChildren(...[`NEEDS MORE VIEWS — ${why}`, ...lines].map(para));
    }
  }

  const para = (t: string, i: number) => {
    const p = document.createElement(i === 0 ? 'strong' : 'p');
    p.textContent = t;
    return p;
  };

  function render(m: Extract<CalWorkerToPage, { type: 'grid' }>): void {
    if (m.ok) {
      statusEl.className = 'cal-status ok';
      statusEl.textContent = m.captured ? 'SHEET FOUND ✓ · captured' : `SHEET FOUND ✓ ${m.skip ? (SKIP_TEXT[m.skip] ?? '') : ''}`;
    } else {
      statusEl.className = 'cal-status bad';
      statusEl.textContent = `NOT FOUND — ${m.reason}`;
    }
    const cov = m.coverage;
    countEl.textContent =
      m.views.length < AUTO_COMPUTE_VIEWS ? `${m.views.length} / ${AUTO_COMPUTE_VIEWS} views` : `${m.views.length} views`;
    const t = cov.tilts;
    hintEl.textContent = cov.complete
      ? `Coverage complete (flat ${t.frontal} · left ${t.left} · right ${t.right} · up ${t.up} · down ${t.down}). Press Compute${m.views.length < AUTO_COMPUTE_VIEWS ? ` or capture ${AUTO_COMPUTE_VIEWS - m.views.length} more` : ''}.`
      : `Still missing: ${cov.missing.join('; ')}. Tilts so far: flat ${t.frontal} · left ${t.left} · right ${t.right} · up ${t.up} · down ${t.down}.`;
    draw(m);
  }

  function draw(m: Extract<CalWorkerToPage, { type: 'grid' }>): void {
    const W = m.width,
      H = m.height;
    const c = clearOverlay(canvas, W, H);
    if (!c) return;
    const { ctx: g, k } = c;
    g.setTransform(k, 0, 0, k, 0, 0);
    const lw = 1 / k;
    // 3×3 coverage: covered cells tinted green with their view count, missing ones outlined amber
    g.font = `${Math.round(16 / k)}px system-ui, sans-serif`;
    for (const c of m.coverage.cells) {
      if (c.covered) {
        g.fillStyle = 'rgba(0, 230, 90, 0.13)';
        g.fillRect(c.x0, c.y0, c.x1 - c.x0, c.y1 - c.y0);
      }
      g.strokeStyle = c.covered ? 'rgba(0, 230, 90, 0.6)' : 'rgba(255, 196, 0, 0.8)';
      g.lineWidth = 2 * lw;
      g.setLineDash(c.covered ? [] : [8 * lw, 6 * lw]);
      g.strokeRect(c.x0 + 2 * lw, c.y0 + 2 * lw, c.x1 - c.x0 - 4 * lw, c.y1 - c.y0 - 4 * lw);
      g.fillStyle = c.covered ? '#00e65a' : '#ffc400';
      g.fillText(c.covered ? `${c.views}` : 'empty', c.x0 + 10 * lw, c.y1 - 10 * lw);
    }
    g.setLineDash([]);
    // captured views' centres
    g.fillStyle = 'rgba(124, 196, 255, 0.9)';
    for (const v of m.views as CalViewSummary[]) {
      g.beginPath();
      g.arc(v.centrePx[0] + 0.5, v.centrePx[1] + 0.5, 5 * lw, 0, 2 * Math.PI);
      g.fill();
    }
    // the dots: rows joined when the whole grid is found, red where the search gave up
    const pts = m.points;
    if (m.ok) {
      g.strokeStyle = m.captured ? '#7cc4ff' : '#00e65a';
      g.lineWidth = 2 * lw;
      g.beginPath();
      pts.forEach((p, i) => (i % m.cols === 0 ? g.moveTo(p[0] + 0.5, p[1] + 0.5) : g.lineTo(p[0] + 0.5, p[1] + 0.5)));
      g.stroke();
    }
    g.strokeStyle = m.ok ? '#00e65a' : '#ff4d4d';
    g.lineWidth = 2.5 * lw;
    for (const p of pts) {
      g.beginPath();
      g.arc(p[0] + 0.5, p[1] + 0.5, 7 * lw, 0, 2 * Math.PI);
      g.stroke();
    }
  }

  const onCompute = () => compute();
  const onReset = () => {
    toWorker({ type: 'reset' });
    autoComputedAt = 0;
    hooks.result = null;
    hooks.verdict = null;
    resultEl.hidden = true;
    useBtn.hidden = true;
  };
  const onCapture = () => toWorker({ type: 'captureNow' });
  const onUse = async () => {
    if (!pending) return;
    await ctx.onCalibrated(pending);
    hooks.saved = true;
    useBtn.hidden = true;
    resultEl.append(para('Saved on this phone and sent to the hub.', 1));
  };
  const onClose = () => close();
  computeBtn.addEventListener('click', onCompute);
  $('cal-reset').addEventListener('click', onReset);
  $('cal-capture').addEventListener('click', onCapture);
  useBtn.addEventListener('click', onUse);
  $('cal-close').addEventListener('click', onClose);

  let closed = false;
  function close(): void {
    if (closed) return;
    closed = true;
    computeBtn.removeEventListener('click', onCompute);
    $('cal-reset').removeEventListener('click', onReset);
    $('cal-capture').removeEventListener('click', onCapture);
    useBtn.removeEventListener('click', onUse);
    $('cal-close').removeEventListener('click', onClose);
    stopPump();
    toWorker({ type: 'stopStream' });
    // frees opencv.js (~120 MB) with the worker
    setTimeout(() => worker.terminate(), 100);
    track.stop();
    video.srcObject = null;
    section.hidden = true;
    canvas.hidden = true;
    hooks.open = false;
    ctx.onClose();
  }
  return close;
}
