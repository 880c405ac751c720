// "Measure this phone": fps and ms per frame at each resolution the camera gives, then the detector alone on recorded
// (synthetic) frames; both sent to the hub as `deviceReport`.
import type { Capture } from './capture.ts';
import * as store from './storage.ts';
import { hooks } from './test-hooks.ts';
import type { Tracker } from './tracking.ts';
import { $, notice } from './ui.ts';

const SIZES: [number, number][] = [
  [640, 480],
  [1280, 720],
  [1920, 1080],
];
let benchmarking = false;

export async function deviceReport(t: Tracker): Promise<void> {
  if (benchmarking) return;
  if (t.paused) return notice('The hub has paused this camera; measure while it is searching or active.', 4000);
  benchmarking = true;
  $('menu').hidden = true;
  const userRes = store.savedResolution();
  const results: { width: number; height: number; fps: number; msPerFrame: number }[] = [];
  try {
    for (const [w, h] of SIZES) {
      notice(`Measuring ${w}×${h}…`);
      store.saveResolution({ width: w, height: h });
      await t.camera.restart();
      const cap = t.capture as Capture | null;
      if (!cap || results.some((r) => r.width === cap.width && r.height === cap.height)) continue;
      await new Promise((r) => setTimeout(r, 1000));
      t.recent.length = 0;
      await new Promise((r) => setTimeout(r, 3000));
      results.push({ width: cap.width, height: cap.height, ...t.rates() });
    }
  } finally {
    store.saveResolution(userRes);
    await t.camera.restart();
    benchmarking = false;
  }
  hooks.deviceReport = results;
  t.hub.send({ type: 'deviceReport', results, userAgent: navigator.userAgent.slice(0, 480) });
  // recorded frames: the worker alone on synthetic frames (5 rings) at every size, without the camera's own cost
  notice('Measuring the detector on recorded frames…');
  const frames = await t.benchFrames(SIZES, 30);
  hooks.deviceReportFrames = frames;
  // the protocol has no source field yet: the user agent says which mode the rows are from
  t.hub.send({
    type: 'deviceReport',
    results: frames.map(({ width, height, fps, msPerFrame }) => ({ width, height, fps, msPerFrame })),
    userAgent: `${navigator.userAgent.slice(0, 480)} [recorded frames]`,
  });
  const fmt = (r: { width: number; height: number; fps: number; msPerFrame: number }) =>
    `${r.width}×${r.height}: ${r.fps.toFixed(1)} fps, ${r.msPerFrame.toFixed(1)} ms/frame`;
  notice(`Camera: ${results.map(fmt).join(' · ')}. Recorded frames: ${frames.map(fmt).join(' · ')} — sent to the hub.`, 10000);
}
