// A phone without a browser: reads a rendered .y4m frame by frame, runs the real wasm detector and the geometry on it,
// and talks to the real hub over WebSocket exactly like the camera app (hello, detections, status, obeys pause/resume).
import { closeSync, openSync, readSync, statSync } from 'node:fs';
import { performance } from 'node:perf_hooks';
import WebSocket from 'ws';
import { computeEdgeDistances, PROTOCOL_VERSION, type DetectedTarget, type Detections } from '@roundel/protocol';
import { ellipseToPose, type CameraModel } from '@roundel/geometry';
import type { Detector, Target } from '@roundel/detector';

/** Frames of a C420 .y4m file (luma planes only), read on demand. */
export class Y4MReader {
  readonly width: number;
  readonly height: number;
  readonly frames: number;
  private readonly fd: number;
  private readonly headerBytes: number;
  private readonly frameBytes: number;
  private readonly buf: Uint8Array;

  constructor(readonly path: string) {
    this.fd = openSync(path, 'r');
    const head = Buffer.alloc(256);
    readSync(this.fd, head, 0, 256, 0);
    const nl = head.indexOf(10);
    const header = head.subarray(0, nl).toString('latin1');
    const w = /W(\d+)/.exec(header),
      h = /H(\d+)/.exec(header);
    if (!header.startsWith('YUV4MPEG2') || !w || !h) throw new Error(`${path}: not a YUV4MPEG2 file`);
    this.width = Number(w[1]);
    this.height = Number(h[1]);
    this.headerBytes = nl + 1;
    this.frameBytes = 6 + (this.width * this.height * 3) / 2;
    const { size } = statSync(path);
    this.frames = Math.floor((size - this.headerBytes) / this.frameBytes);
    this.buf = new Uint8Array(this.width * this.height);
  }

  /** Luma of frame i (the returned buffer is reused by the next call). */
  luma(i: number): Uint8Array {
    if (!(i >= 0 && i < this.frames)) throw new Error(`${this.path}: frame ${i} out of [0, ${this.frames})`);
    readSync(this.fd, this.buf, 0, this.buf.length, this.headerBytes + i * this.frameBytes + 6);
    return this.buf;
  }

  close(): void {
    closeSync(this.fd);
  }
}

/** Detector targets → protocol targets, as the camera app's worker does (true-centre pixel, camera-frame pose, edges). */
export function toDetected(targets: readonly Target[], cam: CameraModel, outerDiameterM: number, innerDiameterM: number): DetectedTarget[] {
  return targets.map((t) => {
    const o = t.outer;
    const ellipse = { cx: o.cx, cy: o.cy, a: Math.max(o.a, o.b), b: Math.min(o.a, o.b), angle: 0 };
    const d: DetectedTarget = {
      ellipse,
      u: o.cx,
      v: o.cy,
      positionCam: null,
      normalCam: null,
      stdM: null,
      edgeDistances: computeEdgeDistances(ellipse, cam.width, cam.height),
      score: Math.min(1, Math.max(0, t.score)),
    };
    try {
      const p = ellipseToPose(cam, t.outer, outerDiameterM, { inner: t.inner, innerDiameterM });
      if (p.position.every(Number.isFinite)) {
        d.u = p.centrePx[0];
        d.v = p.centrePx[1];
        d.positionCam = p.position;
        d.normalCam = p.normal;
        d.stdM = p.stdM.every((x) => Number.isFinite(x) && x >= 0) ? p.stdM : null;
      }
    } catch {
      /* keep the 2D detection */
    }
    return d;
  });
}

export interface NodePhoneFrame {
  frame: number;
  slot: string;
  processingMs: number;
  targets: number;
  fullScan: boolean;
  sentAtMs: number;
}

/** One simulated phone on a real hub socket. */
export class NodePhone {
  paused = false;
  readonly log: NodePhoneFrame[] = [];
  readonly commands: { atMs: number; type: 'pause' | 'resume'; reason: string }[] = [];
  private ws: WebSocket | null = null;
  private lastStatusMs = 0;

  constructor(
    readonly slot: string,
    readonly video: Y4MReader,
    readonly detector: Detector,
    readonly camera: CameraModel,
    private readonly o: { wsUrl: string; token: string; outerDiameterM: number; innerDiameterM: number },
  ) {}

  async connect(): Promise<void> {
    const ws = new WebSocket(this.o.wsUrl, { rejectUnauthorized: false, perMessageDeflate: false });
    this.ws = ws;
    await new Promise<void>((resolve, reject) => {
      ws.on('open', () =>
        ws.send(
          JSON.stringify({
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'camera',
            token: this.o.token,
            deviceId: `node-${this.slot}`,
            slot: this.slot,
            name: `node phone ${this.slot}`,
          }),
        ),
      );
      ws.on('message', (d) => {
        const m = JSON.parse(String(d)) as { type: string; reason?: string; code?: string; message?: string };
        if (m.type === 'welcome') resolve();
        if (m.type === 'error') reject(new Error(`${this.slot}: hub refused: ${m.code} ${m.message}`));
        if (m.type === 'pause' || m.type === 'resume') {
          this.paused = m.type === 'pause';
          this.commands.push({ atMs: Date.now(), type: m.type, reason: m.reason ?? '' });
          this.status();
        }
      });
      ws.on('error', reject);
    });
    this.status();
  }

  private status(): void {
    this.lastStatusMs = Date.now();
    this.ws?.send(
      JSON.stringify({
        type: 'status',
        state: this.paused ? 'paused' : 'active',
        fps: this.paused ? 0 : 15,
        msPerFrame: 2,
        resolution: { width: this.camera.width, height: this.camera.height },
      }),
    );
  }

  /** A phone that captures nothing still reports its state once a second (the hub takes silence as offline). */
  keepAlive(): void {
    if (Date.now() - this.lastStatusMs > 1000) this.status();
  }

  /** Processes video frame `i` captured at `captureTimeMs` (skipped while paused, like the app). */
  step(i: number, captureTimeMs: number): void {
    if (Date.now() - this.lastStatusMs > 1000) this.status();
    if (this.paused || !this.ws) return;
    const luma = this.video.luma(i);
    const t0 = performance.now();
    const r = this.detector.detect(luma, this.video.width, this.video.height);
    const targets = toDetected(r.targets, this.camera, this.o.outerDiameterM, this.o.innerDiameterM);
    const processingMs = performance.now() - t0;
    const msg: Detections = {
      type: 'detections',
      frameId: i,
      captureTimeMs,
      frameWidth: this.video.width,
      frameHeight: this.video.height,
      processingMs,
      targets,
    };
    this.ws.send(JSON.stringify(msg));
    this.log.push({ frame: i, slot: this.slot, processingMs, targets: targets.length, fullScan: r.stats.fullScan, sentAtMs: Date.now() });
  }

  close(): void {
    this.ws?.close();
    this.video.close();
  }
}
