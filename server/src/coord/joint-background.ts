// Registration from passes solved off the hub's event loop: the hub collects views (cheap) in its JointRegistration;
// `kick()` hands a snapshot to a worker thread (joint-worker.ts) when new views came and no solve is running, and the
// result is adopted when it comes back. Until the first one, and wherever a worker cannot start, it solves in line.
import { Worker } from 'node:worker_threads';
import type { JointRegistration, JointRegistrationOptions, JointResult } from './joint-registration.ts';
import type { CamParams } from './joint-solve.ts';

interface Reply {
  version: number;
  result?: JointResult;
  est?: CamParams[];
  error?: string;
}

export class BackgroundJointSolver {
  private worker: Worker | null = null;
  private busy = false;
  private failed = false;
  private closed = false;
  /** Called when the solve in flight ends (adopted, failed or the worker stopped). */
  private waiters: (() => void)[] = [];
  /** When the snapshot in flight, and the one of the latest adopted result, were taken (performance.now(), ms). */
  private sentAtMs = -Infinity;
  private adoptedAtMs = -Infinity;

  constructor(
    private readonly joint: JointRegistration,
    private readonly options: JointRegistrationOptions,
    private readonly warn: (message: string) => void = () => {},
  ) {}

  /** The latest result: the worker's, or one solved here when there is none yet (few views: cheap). */
  result(): JointResult {
    const r = this.joint.latest();
    if (r && (!this.joint.stale || !this.failed)) return r;
    return this.joint.progress();
  }

  /** A solve of the views so far, in the worker, unless one is running or nothing changed. */
  kick(): void {
    if (this.closed || this.busy || !this.joint.stale) return;
    this.send();
  }

  /** Sends the views so far to the worker; false when it cannot run (then they were solved here). */
  private send(): boolean {
    if (this.failed || !this.start()) {
      this.joint.progress();
      return false;
    }
    this.busy = true;
    this.sentAtMs = performance.now();
    this.worker!.postMessage(this.joint.snapshot());
    return true;
  }

  /**
   * Solves every view collected so far, in the worker (in line only where it cannot run): resolves once that result is
   * the latest. The hub's event loop keeps serving cameras and robots meanwhile (an accept on a busy hub solved in line
   * for seconds, and every camera frame in that time went over its budget).
   */
  async solveAll(maxAgeMs = 0): Promise<void> {
    if (this.busy) await new Promise<void>((r) => this.waiters.push(r));
    // (a result on views at most maxAgeMs old will do)
    if (this.closed || !this.joint.stale || (this.joint.latest() && performance.now() - this.adoptedAtMs <= maxAgeMs)) return;
    if (!this.send()) return;
    await new Promise<void>((r) => this.waiters.push(r));
    if (this.failed) this.joint.progress(); // the worker gave up on it: solved here
  }

  private wake(): void {
    const w = this.waiters;
    this.waiters = [];
    for (const f of w) f();
  }

  /** Ends the worker (the session is over). */
  close(): void {
    this.closed = true;
    this.wake();
    void this.worker?.terminate();
    this.worker = null;
  }

  private start(): boolean {
    if (this.worker) return true;
    try {
      // the hub runs its TypeScript through tsx; the worker registers it too (joint-worker-boot.mjs)
      const w = new Worker(new URL('./joint-worker-boot.mjs', import.meta.url), { workerData: this.options });
      w.unref(); // a registration left running never holds the hub's process open
      w.on('message', (m: Reply) => {
        this.busy = false;
        if (m.error || !m.result || !m.est) {
          this.warn(`registration from passes: the solve failed in its worker (${m.error ?? 'no result'}); solving in line`);
          this.fallBack();
          return;
        }
        if (!this.closed) {
          this.joint.adopt(m.result, m.est, m.version);
          this.adoptedAtMs = this.sentAtMs;
        }
        this.wake();
      });
      w.on('error', (err) => {
        this.warn(`registration from passes: its worker thread stopped (${err.message}); solving in line`);
        this.fallBack();
      });
      this.worker = w;
      return true;
    } catch (err) {
      this.warn(`registration from passes: no worker thread (${(err as Error).message}); solving in line`);
      this.failed = true;
      return false;
    }
  }

  private fallBack(): void {
    this.failed = true;
    this.busy = false;
    void this.worker?.terminate();
    this.worker = null;
    this.wake();
  }
}
