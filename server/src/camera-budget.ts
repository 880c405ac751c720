/**
 * A camera's share of the hub's time: the milliseconds its messages took in the current one-second window. Over
 * `budgetMsPerS`, its frames are dropped (large ones unparsed) until the window ends; the camera is told once per
 * window. Each camera has its own budget, so an expensive camera is throttled and never the others.
 */
export class CameraBudget {
  private windowStartMs = -Infinity;
  private usedMs = 0;
  private overUntilMs = -Infinity;
  private lastToldMs = -Infinity;
  /** Windows in which this camera went over budget. */
  throttledWindows = 0;
  /** Frames dropped because of it. */
  droppedFrames = 0;

  constructor(readonly budgetMsPerS: number) {}

  /** True while the camera is over budget: drop its frame. `perfMs` is performance.now(). */
  throttled(perfMs: number): boolean {
    if (perfMs < this.overUntilMs) {
      this.droppedFrames++;
      return true;
    }
    return false;
  }

  /** Adds the time one message took; returns true when this pushed the camera over budget (tell it once). */
  spend(perfMs: number, ms: number): boolean {
    if (perfMs - this.windowStartMs >= 1000) {
      this.windowStartMs = perfMs;
      this.usedMs = 0;
    }
    this.usedMs += ms;
    if (this.usedMs <= this.budgetMsPerS || perfMs < this.overUntilMs) return false;
    this.overUntilMs = this.windowStartMs + 1000;
    this.throttledWindows++;
    return true;
  }

  /** Once per second at most: whether to send another notice now. */
  shouldTell(perfMs: number): boolean {
    if (perfMs - this.lastToldMs < 1000) return false;
    this.lastToldMs = perfMs;
    return true;
  }

  get usedInWindowMs(): number {
    return this.usedMs;
  }
}
