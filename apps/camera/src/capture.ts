// Camera capture: getUserMedia with ideal size and rate, then frames to the worker (MediaStreamTrackProcessor, or the bitmap fallback).
import type { Presented } from './worker/capture-clock.ts';
import type { PageToWorker } from './worker/messages.ts';

export interface CaptureRequest {
  width: number;
  height: number;
  /** Frame rate asked for while tracking, fps. */
  fps: number;
}

export interface Capture {
  stream: MediaStream;
  track: MediaStreamTrack;
  /** What the camera actually delivers (getSettings()). */
  width: number;
  height: number;
  fps: number;
  /** 'processor' = MediaStreamTrackProcessor → worker; 'bitmap' = requestVideoFrameCallback + createImageBitmap. */
  path: 'processor' | 'bitmap';
  /** Asks the camera for another frame rate, keeping the other constraints. */
  setFrameRate(fps: number): Promise<void>;
  stop(): void;
}

type ProcessorCtor = new (init: { track: MediaStreamTrack; maxBufferSize?: number }) => { readable: ReadableStream<VideoFrame> };

/**
 * `max` only below the tracking rate (pause): Chromium's frame-rate adapter drops every frame that arrives a little early
 * when max equals the camera's own rate, which cost a fifth of the frames at 720p.
 */
function constraints(r: CaptureRequest, fps: number): MediaTrackConstraints {
  const frameRate = fps < r.fps ? { ideal: fps, max: fps } : { ideal: fps };
  return { facingMode: { ideal: 'environment' }, width: { ideal: r.width }, height: { ideal: r.height }, frameRate };
}

/** Opens the rear camera and wires its frames to the worker; `video` shows the preview. */
export async function startCapture(
  req: CaptureRequest,
  video: HTMLVideoElement,
  worker: Worker,
  opts: { forceBitmap?: boolean } = {},
): Promise<Capture> {
  if (!navigator.mediaDevices?.getUserMedia) {
    throw new Error(
      window.isSecureContext
        ? 'this browser has no camera API (getUserMedia)'
        : 'the camera needs a secure (https) page; open the hub over https',
    );
  }
  const stream = await navigator.mediaDevices.getUserMedia({ video: constraints(req, req.fps), audio: false });
  const track = stream.getVideoTracks()[0];
  if (!track) throw new Error('getUserMedia returned no video track');
  video.srcObject = stream;
  video.muted = true;
  video.playsInline = true;
  await video.play().catch(() => {});
  const s = track.getSettings();
  const Processor = (globalThis as unknown as { MediaStreamTrackProcessor?: ProcessorCtor }).MediaStreamTrackProcessor;
  let stopFallback = () => {};
  let path: Capture['path'];
  if (Processor && !opts.forceBitmap) {
    // the preview and the processor are two sinks of the same track, so a frame-rate change applies to both
    const processor = new Processor({ track, maxBufferSize: 4 });
    const msg: PageToWorker = { type: 'stream', readable: processor.readable };
    worker.postMessage(msg, [processor.readable as unknown as Transferable]);
    stopFallback = presentedPump(video, worker);
    path = 'processor';
  } else {
    stopFallback = bitmapPump(video, worker);
    path = 'bitmap';
  }
  const cap: Capture = {
    stream,
    track,
    width: s.width ?? video.videoWidth,
    height: s.height ?? video.videoHeight,
    fps: s.frameRate ?? req.fps,
    path,
    async setFrameRate(fps: number) {
      await track.applyConstraints(constraints(req, fps)).catch(() => {});
      cap.fps = track.getSettings().frameRate ?? fps;
    },
    stop() {
      stopFallback();
      const m: PageToWorker = { type: 'stopStream' };
      worker.postMessage(m);
      for (const t of stream.getTracks()) t.stop();
      video.srcObject = null;
    },
  };
  return cap;
}

type FrameCallback = (now: number, meta: { captureTime?: number; mediaTime: number }) => void;
type VideoWithRvfc = HTMLVideoElement & {
  requestVideoFrameCallback?: (cb: FrameCallback) => number;
  cancelVideoFrameCallback?: (id: number) => void;
};

/**
 * The preview's presented frames (requestVideoFrameCallback's mediaTime and captureTime) to the worker, a few at a time:
 * its capture clock pairs them with the stream's timestamps (worker/capture-clock.ts). Nothing is sent where the browser
 * gives no captureTime. Returns the stop function.
 */
function presentedPump(video: HTMLVideoElement, worker: Worker): () => void {
  const v = video as VideoWithRvfc;
  if (!v.requestVideoFrameCallback) return () => {};
  let stopped = false;
  let id = 0;
  let batch: Presented[] = [];
  const onFrame: FrameCallback = (_now, meta) => {
    if (stopped) return;
    if (meta.captureTime !== undefined && Number.isFinite(meta.captureTime)) {
      batch.push([meta.mediaTime, performance.timeOrigin + meta.captureTime]);
      if (batch.length >= 4) {
        const m: PageToWorker = { type: 'presented', frames: batch };
        worker.postMessage(m);
        batch = [];
      }
    }
    id = v.requestVideoFrameCallback!(onFrame);
  };
  id = v.requestVideoFrameCallback(onFrame);
  return () => {
    stopped = true;
    v.cancelVideoFrameCallback?.(id);
  };
}

/** Fallback: one ImageBitmap per new video frame, at most one in flight; frames that arrive while the worker is busy are skipped. */
export function bitmapPump(video: HTMLVideoElement, worker: Worker): () => void {
  let busy = false;
  let stopped = false;
  const onDone = (ev: MessageEvent<{ type: string }>) => {
    if (ev.data?.type === 'bitmapDone') busy = false;
  };
  worker.addEventListener('message', onDone);
  const rvfc = (video as VideoWithRvfc).requestVideoFrameCallback?.bind(video);
  const onFrame = async (_now?: number, meta?: { captureTime?: number }) => {
    if (stopped) return;
    schedule();
    if (busy || video.videoWidth === 0) return;
    busy = true;
    try {
      const bitmap = await createImageBitmap(video);
      const captureTimeMs = performance.timeOrigin + (meta?.captureTime ?? performance.now());
      const m: PageToWorker = { type: 'bitmap', bitmap, captureTimeMs };
      worker.postMessage(m, [bitmap]);
    } catch {
      busy = false;
    }
  };
  const schedule = () => {
    if (stopped) return;
    if (rvfc) rvfc(onFrame);
    else setTimeout(onFrame, 1000 / 30);
  };
  schedule();
  return () => {
    stopped = true;
    worker.removeEventListener('message', onDone);
  };
}
