// Test hooks (globalThis.__roundelDashboard): what the page drew and holds, read by the browser suites in tests/; the
// panels also leave their newest banners, recordings, toasts and print-sheet state here.
import type { ConsumerToHub } from '@roundel/protocol';
import type { App } from './app.ts';
import { HEADING_PX } from './map-types.ts';
import {
  BACKGROUND,
  FOOTPRINT_FILL_ALPHA,
  HEADING_COLOUR,
  ID_BADGE_FILL,
  ID_BADGE_TEXT,
  OVERLAP_FILL_ALPHA,
  PROPOSED_COLOUR,
  STATE_COLOURS,
  TARGET_COLOUR,
  VELOCITY_COLOUR,
} from './palette.ts';
import { guidance, neededOf, OVERLAP_COLOURS } from './registration.ts';

export const hooks: Record<string, unknown> = { authenticated: false, gate: null };
(globalThis as unknown as { __roundelDashboard: unknown }).__roundelDashboard = hooks;

export function installHooks(app: App): void {
  const map = app.map;
  const q = (xs: number[], p: number) => {
    if (!xs.length) return NaN;
    const s = [...xs].sort((a, b) => a - b);
    return s[Math.min(s.length - 1, Math.floor(p * s.length))];
  };
  Object.assign(hooks, {
    authenticated: true,
    gate: null,
    worldToScreen: (x: number, y: number) => map.worldToScreen(x, y),
    screenToWorld: (x: number, y: number) => map.screenToWorld(x, y),
    drawn: () => map.drawn,
    targets: () => Object.fromEntries([...map.tracks.values()].map((t) => [t.id, { position: t.pose.position, timeMs: t.lastMs }])),
    cameras: () => app.cameras,
    camerasTimeMs: () => app.camerasTimeMs,
    config: () => app.config,
    posesReceived: () => app.posesReceived,
    timeline: () => app.timeline.drawn,
    frameStats: () => {
      const s = map.stats;
      return {
        frames: s.frames,
        drawMs: { median: q(s.drawMs, 0.5), p95: q(s.drawMs, 0.95), max: q(s.drawMs, 1) },
        intervalMs: { median: q(s.intervalsMs, 0.5), p95: q(s.intervalsMs, 0.95), max: q(s.intervalsMs, 1) },
      };
    },
    resetFrameStats: () => map.resetStats(),
    setContinuous: (on: boolean) => {
      map.continuous = on;
      map.invalidate();
    },
    fit: () => map.fit(true),
    /** Median colour of the (2r+1)² CSS-pixel patch around (x, y) of the map canvas, [r, g, b]. */
    pixelAt: (x: number, y: number, r = 0) => {
      const ctx = map.canvas.getContext('2d')!;
      const dpr = map.canvas.width / map.canvas.getBoundingClientRect().width;
      const d = ctx.getImageData(
        Math.round((x - r) * dpr),
        Math.round((y - r) * dpr),
        Math.round((2 * r + 1) * dpr),
        Math.round((2 * r + 1) * dpr),
      ).data;
      const ch = [0, 1, 2].map((k) => {
        const v: number[] = [];
        for (let i = k; i < d.length; i += 4) v.push(d[i]);
        return q(v, 0.5);
      });
      return ch;
    },
    palette: {
      states: STATE_COLOURS,
      target: TARGET_COLOUR,
      background: BACKGROUND,
      fillAlpha: FOOTPRINT_FILL_ALPHA,
      heading: HEADING_COLOUR,
      velocity: VELOCITY_COLOUR,
      idBadge: ID_BADGE_FILL,
      idText: ID_BADGE_TEXT,
      proposed: PROPOSED_COLOUR,
      overlaps: OVERLAP_COLOURS,
      overlapAlpha: OVERLAP_FILL_ALPHA,
      headingPx: HEADING_PX,
    },
    /** Newest registration message, the thresholds in force and the guidance sentence. */
    registration: () => {
      const { registration: m, regSent, regError } = app.registration;
      return m
        ? { message: m, needed: neededOf(m, regSent), guidance: guidance(m, neededOf(m, regSent)), error: regError }
        : { message: null, error: regError };
    },
    /** Sends a protocol message as this page (e.g. a request a stale second tab would send). */
    send: (m: ConsumerToHub) => app.conn.send(m),
  });
}
