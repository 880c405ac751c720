// The tracking screen: the overlay drawn over the preview, the state and performance lines, the target list and the
// overlap check, refreshed from the tracker.
import { drawOverlay } from './overlay.ts';
import { TargetList } from './target-list.ts';
import { hooks } from './test-hooks.ts';
import type { Tracker } from './tracking.ts';
import { $, renderConnection } from './ui.ts';
import type { FrameResult } from './worker/messages.ts';

export function startScreen(t: Tracker): void {
  const canvas = $<HTMLCanvasElement>('overlay');
  const where = $('where'),
    stateEl = $('state'),
    perf = $('perf');
  const list = new TargetList($('targets'));
  /** Redraws only when something changed: a new result, pause/resume, settings, or the data going stale. */
  let drawnKey = '';
  function render(): void {
    const { lastFrame, paused, settings } = t;
    const stale = paused || performance.now() - t.lastFrameAt > 500;
    const size = lastFrame ?? t.capture;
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
    const { lastFrame, paused, capture } = t;
    if (t.hub.state.kind === 'waiting') renderConnection(t.hub.state);
    const state = paused ? 'paused' : hooks.state;
    stateEl.textContent = state.toUpperCase();
    stateEl.className = `state state-${state}`;
    const { fps, msPerFrame } = t.rates();
    const tm = hooks.lastTimings;
    perf.textContent = paused
      ? `paused · ${capture?.width ?? '–'}×${capture?.height ?? '–'}`
      : `${fps.toFixed(1)} fps · ${msPerFrame.toFixed(1)} ms` +
        (tm ? ` (${tm.grabMs.toFixed(1)}+${tm.detectMs.toFixed(1)}+${tm.locateMs.toFixed(1)})` : '');
    where.textContent = `${t.join.hubLabel} · slot ${hooks.slot ?? t.join.slot ?? '?'}${hooks.uncalibrated ? ' · uncalibrated' : ''}`;
    if (hooks.overlap && lastFrame)
      updateOverlap(lastFrame, performance.now() - t.lastFrameAt > 500 ? [] : lastFrame.targets, t.settings.handoff.edgeThreshold);
    list.render(paused ? [] : (lastFrame?.targets ?? []));
  }, 250);
}

/** Per edge: a marker fully inside the frame (all its edge distances >= 1 px) and within the near-edge band of that edge. */
function updateOverlap(f: FrameResult, targets: FrameResult['targets'], edgeThreshold: number): void {
  const band = Math.max(edgeThreshold, 0.25);
  const whole = targets.filter(
    (t) => Math.min(t.edgeDistances.left, t.edgeDistances.right, t.edgeDistances.top, t.edgeDistances.bottom) >= 1,
  );
  const near = (e: 'left' | 'right' | 'top' | 'bottom') =>
    whole.some((t) => t.edgeDistances[e] <= band * (e === 'left' || e === 'right' ? f.width : f.height));
  const o = { left: near('left'), right: near('right'), top: near('top'), bottom: near('bottom') };
  hooks.overlap = o;
  for (const e of ['left', 'right', 'top', 'bottom'] as const) {
    const el = $(`ov-${e}`);
    el.className = `ov ov-${e}${o[e] ? ' ok' : ''}`;
    el.textContent = o[e] ? `✓ marker whole near ${e} edge` : `no whole marker near ${e} edge`;
  }
}
