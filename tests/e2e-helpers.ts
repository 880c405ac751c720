// Multi-phone end-to-end harness: the scenario both suites play (videos restarted together, registration from the
// robots' passes, accept, the next pass evaluated), its report and its checks. The phones are in e2e-phones.ts, the
// run (hub, phones, dashboard, robot) in e2e-run.ts, the evaluation against the rendered truth in e2e-eval.ts.
import { expect } from 'vitest';
import type { CameraInfo, RegistrationMessage } from '@roundel/protocol';
import { cameraTruth, phaseFrames, stampCellWidth, type MultiCamScene } from '@roundel/scene';
import { sleep, until } from './browser-helpers.ts';
import { buildApps, prioritizeCapture } from './e2e-phones.ts';
import { request, restartVideos, sceneNowMs, sceneSpreadMs, startRun, waitForFrame, type E2ERun } from './e2e-run.ts';
import {
  countAt,
  handoffChecks,
  largestGapFrames,
  percentile,
  poseErrors,
  registrationErrors,
  sceneTimeAt,
  truthAt,
  videoLagOf,
  type HandoffCheck,
  type PoseError,
} from './e2e-eval.ts';

export * from './e2e-phones.ts';
export * from './e2e-run.ts';
export * from './e2e-eval.ts';
/** Frame range of a phase. */
export { phaseFrames, stampCellWidth };
export { sleep, until };

// ---------------------------------------------------------------- the scenario: restart, wand, accept, crossing

export interface ScenarioResult {
  restartSpreadMs: number;
  accepted: RegistrationMessage;
  acceptEpochMs: number;
  crossFromMs: number;
  crossToMs: number;
  /** Crossing-phase poses (after the settle time) with their errors. */
  errors: PoseError[];
  /** Processed-frame counter samples per phone: [epoch ms, processed]. */
  counters: Record<string, [number, number][]>;
  handoff: { edgeThreshold: number; pauseAfterMisses: number };
  /** Largest spread of the phones' scene times during the crossing, ms (the fake cameras' playback drifting apart). */
  maxSpreadMs: number;
  /** Per phone: how far its video played behind the least late phone's during the crossing (median, lowest, highest), ms. */
  playbackDelayMs: Record<string, number>;
  playbackDelayRangeMs: Record<string, [number, number]>;
  /** Per phone: the hub's estimate of the same (CameraInfo.lag at the crossing's end; null: none). */
  hubLag: Record<string, CameraInfo['lag'] | null>;
}

/**
 * Per phone, every 500 ms in [fromMs, toMs]: how late it shows the world behind the least late phone (its stamps behind
 * the others' — file playback — plus its video's own lag), ms; and the largest spread of the phones' scene times.
 */
export function playbackDelays(run: E2ERun, fromMs: number, toMs: number): { maxSpreadMs: number; delays: Record<string, number[]> } {
  let maxSpreadMs = 0;
  const delays: Record<string, number[]> = Object.fromEntries(run.phones.map((p) => [p.slot, []]));
  for (let t = fromMs; t < toMs; t += 500) {
    maxSpreadMs = Math.max(maxSpreadMs, sceneSpreadMs(run, t));
    const now = Object.fromEntries(Object.entries(sceneNowMs(run, t)).map(([slot, s]) => [slot, s - videoLagOf(run, slot) * 1000]));
    const lead = Math.max(...Object.values(now).filter(Number.isFinite));
    for (const [slot, s] of Object.entries(now)) if (Number.isFinite(s)) delays[slot].push(lead - s);
  }
  return { maxSpreadMs, delays };
}

/**
 * How unevenly each phone's fake camera stamps its frames, ms: the RMS of its frames' capture times (epoch) about a
 * straight line through them against their scene index, over [fromMs, toMs]. A real camera stamps at the sensor;
 * Chromium's file player stamps when its timer fires, and on a busy machine that jitters — to the registration it is
 * time jitter, a view moved along the track by speed × it.
 */
export function stampJitterMs(run: E2ERun, fromMs: number, toMs: number): Record<string, number> {
  return Object.fromEntries(
    run.phones.map((p) => {
      const fs = p.frames.filter((f) => f.gen === run.gen[p.slot] && f.captureEpochMs >= fromMs && f.captureEpochMs <= toMs);
      if (fs.length < 10) return [p.slot, NaN];
      const n = fs.length,
        mx = fs.reduce((a, f) => a + f.index, 0) / n,
        my = fs.reduce((a, f) => a + f.captureEpochMs, 0) / n;
      let sxy = 0,
        sxx = 0;
      for (const f of fs) {
        sxy += (f.index - mx) * (f.captureEpochMs - my);
        sxx += (f.index - mx) ** 2;
      }
      const b = sxx > 0 ? sxy / sxx : 0;
      const ss = fs.reduce((a, f) => a + (f.captureEpochMs - my - b * (f.index - mx)) ** 2, 0);
      return [p.slot, Math.sqrt(ss / Math.max(1, n - 2))];
    }),
  );
}

/** What the hub and the phones' videos did while registration collected (logged at the wand phase's end). */
function collectionReport(run: E2ERun, fromMs: number, toMs: number): string {
  const { maxSpreadMs, delays } = playbackDelays(run, fromMs, toMs);
  const st = run.hub.stats;
  const late = Object.entries(delays)
    .map(
      ([slot, xs]) =>
        `${slot} ${xs.length ? `${Math.min(...xs).toFixed(0)}/${percentile(xs, 50).toFixed(0)}/${Math.max(...xs).toFixed(0)}` : '-'}`,
    )
    .join(', ');
  const jitter = Object.entries(stampJitterMs(run, fromMs, toMs))
    .map(([slot, j]) => `${slot} ${j.toFixed(1)}`)
    .join(', ');
  return (
    `while collecting: phones' playback behind the least late (min/median/max) ${late} ms, scene-time spread up to ${maxSpreadMs.toFixed(0)} ms, frame stamps jitter (RMS) ${jitter} ms; ` +
    `hub: ${st.messagesIn} messages in, ${st.overBudgetFrames} frames over budget, ${st.implausibleFrames} implausible, errors sent ${JSON.stringify(st.errorsSent)}`
  );
}

/** Each phone's capture clock: the camera app's source, and the judge's (with how far the quickest arrival alone would map). */
async function logClocks(run: E2ERun, log: (l: string) => void): Promise<void> {
  // frames whose content (scene index) does not advance with their stamps: a file player that repeated or skipped one
  const fps = run.scene.fps;
  const content = run.phones.map((p) => {
    const fs = p.currentGen();
    let repeats = 0,
      skips = 0,
      n = 0;
    for (let i = 1; i < fs.length; i++) {
      const dStamp = Math.round(((fs[i].captureEpochMs - fs[i - 1].captureEpochMs) * fps) / 1000);
      const dIndex = fs[i].index - fs[i - 1].index;
      if (dIndex < 0) continue; // the scene restarted
      n++;
      if (dIndex < dStamp) repeats++;
      else if (dIndex > dStamp) skips++;
    }
    return `${p.slot} ${repeats} behind / ${skips} ahead of ${n}`;
  });
  log(`frames whose scene index does not advance with their stamps: ${content.join(', ')}`);
  // the hub's clock offset per camera over the run (hub − camera; all on one machine, so truly 0)
  const offs = new Map<string, { o: number[]; r: number[] }>();
  for (const m of run.admin.messages)
    if (m.type === 'cameras')
      for (const c of (m as unknown as { cameras: CameraInfo[] }).cameras) {
        if (c.slot === null) continue;
        const e = offs.get(c.slot) ?? { o: [], r: [] };
        if (c.clock) {
          e.o.push(c.clock.offsetMs);
          if (c.clock.rttMs !== null) e.r.push(c.clock.rttMs);
        }
        offs.set(c.slot, e);
      }
  log(
    `hub clock offsets over the run (min / max ms; best round trip min / max): ${[...offs]
      .map(
        ([slot, e]) =>
          `${slot} ${Math.min(...e.o).toFixed(1)} / ${Math.max(...e.o).toFixed(1)} (${Math.min(...e.r).toFixed(1)} / ${Math.max(...e.r).toFixed(1)})`,
      )
      .join(', ')}`,
  );
  const appClocks = await Promise.all(
    run.phones.map((p) =>
      p
        .hooks<{ clock: string; clockLeadMs: number | null }>('__roundel.counters')
        .then((c) => `${c.clock}${c.clockLeadMs === null ? '' : ` (the quickest arrival alone ${c.clockLeadMs.toFixed(1)} ms later)`}`)
        .catch(() => '?'),
    ),
  );
  log(
    `capture clocks (capture-clock.ts): ${run.phones
      .map((p, i) => {
        const j = p.clockReport();
        return `${p.slot} app ${appClocks[i]}, judge ${j ? `${j.source} (the quickest arrival alone ${j.arrivalMinusPairedMs.toFixed(1)} ms later)` : 'none'}`;
      })
      .join('; ')}`,
  );
}

/** Plays the scene once from frame 0: registration while the wand phase runs, accept at its end, then the crossing phase. */
export async function runScenario(
  run: E2ERun,
  log: (l: string) => void,
  o: { settleS?: number; atCrossingEnd?: () => Promise<void>; restarts?: number; maxSpreadMs?: number } = {},
): Promise<ScenarioResult> {
  const { scene } = run;
  const [, wandEnd] = phaseFrames(scene, 'wand');
  const [, crossEnd] = phaseFrames(scene, 'crossing');
  // Restart all videos at once; again while the phones' scene times are far apart a second later (each page takes its
  // own time to reopen the camera, and a busy machine stalls a file player now and then).
  let spread = Infinity;
  for (let k = 0; k < (o.restarts ?? 8) && spread > (o.maxSpreadMs ?? 35); k++) {
    const start = await restartVideos(run, scene.fps + 1 + (k % 2));
    const prio = prioritizeCapture(run);
    await sleep(1200);
    for (const p of run.phones) await p.pull();
    spread = sceneSpreadMs(run, Date.now() - 100);
    log(
      `videos restarted together: start spread ${start.toFixed(0)} ms, scene-time spread 1 s later ${spread.toFixed(0)} ms (${prio.threads} capture threads prioritised, ${prio.realtime} file players real-time)`,
    );
  }
  await request(run.admin, { type: 'startRegistration' });
  const collectFromMs = Date.now();
  const counters: Record<string, [number, number][]> = Object.fromEntries(run.phones.map((p) => [p.slot, []]));
  let sampling = true;
  const sampler = (async () => {
    while (sampling) {
      for (const p of run.phones) {
        const c = await p.hooks<number>('__roundel.counters.processed').catch(() => NaN);
        counters[p.slot].push([Date.now(), c]);
      }
      await sleep(250);
    }
  })();
  try {
    await waitForFrame(run, wandEnd, (scene.phases.find((x) => x.name === 'wand')!.toS + 40) * 1000);
    const wandSeenMs = Date.now();
    const last = run.registrations.at(-1);
    log(
      `wand phase over: ${last ? `${last.overlaps.map((x) => `${x.a}|${x.b} ${x.pairs} pairs${x.ready ? '' : ` (${x.reason})`}`).join(', ')}` : 'no progress message'}`,
    );
    // accept first (the next pass is measured from its answer), then the reports on what was collected
    const from = run.admin.messages.length;
    const askedMs = Date.now();
    const refused = await request(run.admin, { type: 'acceptRegistration' }, 15_000).then(
      () => null,
      (e: unknown) => e,
    );
    const acceptEpochMs = Date.now();
    for (const p of run.phones) await p.pull();
    log(collectionReport(run, collectFromMs, askedMs));
    await logClocks(run, log);
    if (refused) throw refused;
    const sceneNow = sceneTimeAt(run, run.phones[0].slot, acceptEpochMs, true);
    log(
      `acceptRegistration answered in ${acceptEpochMs - askedMs} ms (its solve on every view runs in the hub's worker thread); asked ${((askedMs - wandSeenMs) / 1000).toFixed(1)} s after the wand phase ended; scene time then ${sceneNow?.toFixed(1)} s, the crossing phase ${scene.phases.find((x) => x.name === 'crossing')!.fromS}–${scene.phases.find((x) => x.name === 'crossing')!.toS} s`,
    );
    const accepted = (await run.admin.next(
      (m) => m.type === 'registration' && m.state === 'accepted',
      5000,
      from,
    )) as unknown as RegistrationMessage;
    await waitForFrame(
      run,
      crossEnd - 1,
      (scene.phases.find((x) => x.name === 'crossing')!.toS - scene.phases.find((x) => x.name === 'crossing')!.fromS + 40) * 1000,
    );
    await o.atCrossingEnd?.();
    await sleep(300);
    for (const p of run.phones) await p.pull();
    await logClocks(run, log);
    const settleMs = (o.settleS ?? 1) * 1000;
    const crossFromMs = acceptEpochMs + settleMs;
    // end of the crossing: when the last phone showed the phase's last frame
    const crossToMs = Math.max(...run.phones.map((p) => p.captureOf(crossEnd - 1, run.gen[p.slot]) ?? -Infinity));
    if (!Number.isFinite(crossToMs)) throw new Error('no phone showed the last crossing frame');
    const errors = poseErrors(
      run,
      run.poses.filter((p) => (p.pose.timeMs ?? 0) >= crossFromMs && (p.pose.timeMs ?? 0) <= crossToMs),
    );
    const settings = await run.phones[0].hooks<{ edgeThreshold: number; pauseAfterMisses: number }>('__roundel.settings.handoff');
    const { maxSpreadMs, delays } = playbackDelays(run, crossFromMs, crossToMs);
    const playbackDelayMs = Object.fromEntries(Object.entries(delays).map(([slot, xs]) => [slot, percentile(xs, 50)]));
    const playbackDelayRangeMs = Object.fromEntries(
      Object.entries(delays).map(([slot, xs]) => [slot, [Math.min(...xs), Math.max(...xs)] as [number, number]]),
    );
    const cams = [...run.admin.messages].reverse().find((m) => m.type === 'cameras') as { cameras: CameraInfo[] } | undefined;
    const hubLag = Object.fromEntries(run.phones.map((p) => [p.slot, cams?.cameras.find((c) => c.slot === p.slot)?.lag ?? null]));
    return {
      restartSpreadMs: spread,
      accepted,
      acceptEpochMs,
      crossFromMs,
      crossToMs,
      errors,
      counters,
      handoff: settings,
      maxSpreadMs,
      playbackDelayMs,
      playbackDelayRangeMs,
      hubLag,
    };
  } finally {
    sampling = false;
    await sampler;
  }
}

/** The crossing's numbers as one line per item, for the console. */
export function report(run: E2ERun, r: ScenarioResult, checks: HandoffCheck[]): string[] {
  const lines: string[] = [];
  const regs = registrationErrors(run, r.accepted);
  lines.push(
    `registration vs rendered placement: ${regs.map((x) => `${x.slot} yaw ${x.yawErrDeg.toFixed(3)}° (placed ${x.renderedYawDeg.toFixed(2)}°), position ${(x.posErrM * 1000).toFixed(2)} mm (placed ${x.renderedOffsetMm.toFixed(1)} mm off)`).join('; ')}`,
  );
  const e = r.errors.map((x) => x.errorM * 1000);
  lines.push(
    `world error after registration, ${e.length} poses: median ${percentile(e, 50).toFixed(2)} mm, p95 ${percentile(e, 95).toFixed(2)} mm, p99 ${percentile(e, 99).toFixed(2)} mm, max ${Math.max(...e).toFixed(2)} mm`,
  );
  lines.push(
    `world error under each camera (median / p99): ${Object.entries(
      worldErrorBySlot(
        r,
        run.phones.map((p) => p.slot),
      ),
    )
      .map(([slot, x]) => `${slot} ${(x.median * 1000).toFixed(2)} / ${(x.p99 * 1000).toFixed(2)} mm (${x.n})`)
      .join(', ')}`,
  );
  lines.push(
    `registration accepted: ${r.accepted.cameras.map((c) => `${c.slot} Δyaw ${c.deltaYawDeg.toFixed(2)}° Δ ${(Math.hypot(c.deltaM[0], c.deltaM[1]) * 1000).toFixed(1)} mm`).join(', ')}; passes seen: ${r.accepted.overlaps.map((o) => `${o.a}|${o.b} ${o.pairs}`).join(', ')}`,
  );
  const worst = [...r.errors].sort((a, b) => b.errorM - a.errorM).slice(0, 6);
  lines.push(
    `largest world errors: ${worst.map((x) => `${(x.errorM * 1000).toFixed(1)} mm at +${(((x.pose.pose.timeMs ?? 0) - r.crossFromMs) / 1000).toFixed(2)} s (${(x.pose.pose.cameras ?? []).join('+')}, ${Math.hypot(x.pose.pose.velocity?.[0] ?? 0, x.pose.pose.velocity?.[1] ?? 0).toFixed(2)} m/s)`).join('; ')}`,
  );
  if (worst[0] && worst[0].errorM > 0.01) {
    const tw = worst[0].pose.pose.timeMs ?? 0;
    const near = r.errors
      .filter((x) => x.target === worst[0].target && Math.abs((x.pose.pose.timeMs ?? 0) - tw) <= 500)
      .sort((a, b) => (a.pose.pose.timeMs ?? 0) - (b.pose.pose.timeMs ?? 0));
    lines.push(
      `  around it: ${near.map((x) => `${((x.pose.pose.timeMs ?? 0) - tw).toFixed(0)} ms ${(x.pose.pose.cameras ?? []).join('+')} ${(x.errorM * 1000).toFixed(1)} mm (latency ${(x.pose.receivedEpochMs - (x.pose.pose.timeMs ?? 0)).toFixed(0)} ms)`).join(', ')}`,
    );
    const ev = run.events
      .filter((e) => Math.abs(e.timeMs - tw) < 1000)
      .map((e) => `${(e.timeMs - tw).toFixed(0)} ms ${e.kind} ${e.camera}`);
    lines.push(`  events around it: ${ev.join(', ') || 'none'}`);
  }
  const targets = [...new Set(r.errors.map((x) => x.target))].sort();
  for (const t of targets) {
    const ps = r.errors.filter((x) => x.target === t);
    const g = largestGapFrames(
      run,
      ps.map((x) => x.pose),
      r.crossFromMs,
      r.crossToMs,
    );
    lines.push(
      `target ${t}: ${ps.length} poses, track ids ${[...new Set(ps.map((x) => x.pose.pose.targetId))].join(',')}, largest gap ${g.frames} frames at +${((g.atMs - r.crossFromMs) / 1000).toFixed(2)} s`,
    );
    if (g.frames > 2) {
      const near = run.events
        .filter((e) => Math.abs(e.timeMs - g.atMs) < 2000)
        .map((e) => `${((e.timeMs - r.crossFromMs) / 1000).toFixed(2)} ${e.kind} ${e.camera} (${e.reason})`);
      const sc = sceneTimeAt(run, run.phones[0].slot, g.atMs, true) ?? 0;
      const where = run.scene.rig.cameras
        .filter((c) => cameraTruth(run.scene, c, truthAt(run, sc)).some((x) => x.target === t && x.inFrame))
        .map((c) => c.slot);
      lines.push(`  around that gap (target in view of ${where.join(', ') || 'none'} at scene ${sc.toFixed(2)} s): ${near.join('; ')}`);
      // what each phone processed from 250 ms before the gap to 250 ms after it (its counter is sampled every 250 ms)
      const gapEnd = g.atMs + ((g.frames + 1) * 1000) / run.scene.fps;
      lines.push(
        `  frames processed by each phone from 250 ms before to 250 ms after it: ${run.phones.map((p) => `${p.slot} ${(countAt(r.counters[p.slot], gapEnd + 250) - countAt(r.counters[p.slot], g.atMs - 250)).toFixed(0)}`).join(', ')} (${(((gapEnd - g.atMs + 500) * run.scene.fps) / 1000).toFixed(0)} frames of video)`,
      );
    }
  }
  const ids = new Map<string, [number, number, number]>();
  for (const x of r.errors) {
    const t = x.pose.pose.timeMs ?? 0,
      id = x.pose.pose.targetId,
      v = ids.get(id);
    ids.set(id, v ? [Math.min(v[0], t), Math.max(v[1], t), v[2] + 1] : [t, t, 1]);
  }
  lines.push(
    `track ids: ${[...ids].map(([id, [a, b, n]]) => `${id} ${n} poses from +${((a - r.crossFromMs) / 1000).toFixed(2)} s to +${((b - r.crossFromMs) / 1000).toFixed(2)} s`).join('; ')}`,
  );
  const desync = (t: number) => sceneSpreadMs(run, t);
  lines.push(
    `scene-time spread between the phones (their video playback drifts apart): ${[r.acceptEpochMs - 20_000, r.acceptEpochMs - 5000, r.crossFromMs, (r.crossFromMs + r.crossToMs) / 2, r.crossToMs - 500].map((t) => desync(t).toFixed(0)).join(', ')} ms (wand … crossing end)`,
  );
  lines.push(
    `frames late behind the least late phone, hub's estimate (its source; * = corrected) vs measured (video playback, median over the crossing): ${run.phones
      .map((p) => {
        const h = r.hubLag[p.slot];
        const range = r.playbackDelayRangeMs[p.slot];
        return `${p.slot} ${h ? `${h.ms.toFixed(0)} ± ${h.stdMs.toFixed(1)} (${h.source ?? '?'}${h.corrected ? ' *' : ''})` : 'none'} vs ${(r.playbackDelayMs[p.slot] ?? NaN).toFixed(0)} (${range ? `${range[0].toFixed(0)}–${range[1].toFixed(0)}` : '-'}) ms`;
      })
      .join(', ')}`,
  );
  const lat = r.errors.map((x) => x.pose.receivedEpochMs - (x.pose.pose.timeMs ?? NaN));
  const latTrue = r.errors.map((x) => x.pose.receivedEpochMs - x.trueCaptureEpochMs);
  lines.push(
    `capture → robot latency (loopback): p50 ${percentile(lat, 50).toFixed(1)} ms, p99 ${percentile(lat, 99).toFixed(1)} ms from the reported capture times; ` +
      `p50 ${percentile(latTrue, 50).toFixed(1)} ms, p99 ${percentile(latTrue, 99).toFixed(1)} ms from the frames' own capture timestamps`,
  );
  const st = run.hub.stats;
  lines.push(
    `hub over the whole run: ${st.messagesIn} messages in, ${st.overBudgetFrames} camera frames dropped over the time budget, ${st.trimmedTargets} targets trimmed, ${st.internalErrors} internal errors, errors sent ${JSON.stringify(st.errorsSent)}`,
  );
  for (const c of checks)
    lines.push(
      `${c.slot}: processed ${c.processed.toFixed(0)} of ${c.frames} frames; target wholly in view ${c.inView}, policy needs ${c.needed}; paused for ${(c.pausedWhenIdle * 100).toFixed(0)}% of the frames it was not needed; ` +
        `hand-offs in: ${c.entries.map((x) => `${run.scene.targets.length > 1 ? `target ${x.target} ` : ''}from ${x.fromSlot} ${x.resumedBeforeExit ? `resumed ${Number.isFinite(x.marginMs) ? `${x.marginMs.toFixed(0)} ms` : '(never paused)'} before the target left it` : 'NOT running when the target left it'}`).join(', ') || 'none'}`,
    );
  return lines;
}

// ---------------------------------------------------------------- what both end-to-end suites do and check

/**
 * A suite's beforeAll: builds the apps, starts the run (handed to onRun at once, so afterAll can dispose of it even
 * when the scenario fails), plays the scenario and logs its report.
 */
export async function setUpScenario(
  scene: MultiCamScene,
  o: { workDir: string; log: (l: string) => void; onRun: (run: E2ERun) => void; atCrossingEnd?: (run: E2ERun) => Promise<void> },
): Promise<{ result: ScenarioResult; checks: HandoffCheck[] }> {
  const t0 = Date.now();
  buildApps();
  o.log(`apps built in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  const run = await startRun(scene, { workDir: o.workDir, log: o.log });
  o.onRun(run);
  const result = await runScenario(run, o.log, { atCrossingEnd: o.atCrossingEnd && (() => o.atCrossingEnd!(run)) });
  const checks = handoffChecks(run, result);
  for (const l of report(run, result, checks)) o.log(l);
  o.log(`whole run ${((Date.now() - t0) / 1000).toFixed(0)} s`);
  return { result, checks };
}

/** Registration recovered every slot's rendered placement to ≤ 0.2° and ≤ 5 mm, and the placements really were off. */
export function expectPlacementsRecovered(run: E2ERun, result: ScenarioResult, slots: string[]): void {
  const regs = registrationErrors(run, result.accepted);
  expect(regs.map((r) => r.slot).sort()).toEqual([...slots].sort());
  for (const r of regs) {
    expect(Math.abs(r.yawErrDeg), `${r.slot} yaw`).toBeLessThanOrEqual(0.2);
    expect(r.posErrM, `${r.slot} position`).toBeLessThanOrEqual(0.005);
  }
  expect(Math.max(...run.scene.rig.cameras.map((c) => Math.abs(c.error.yawDeg)))).toBeGreaterThan(0.3);
}

/** World error of the crossing's poses: median ≤ 5 mm, p99 ≤ 15 mm, over all and (`slots`) under every camera. */
export function expectWorldError(result: ScenarioResult, slots: string[] = []): void {
  const e = result.errors.map((x) => x.errorM);
  const why = `phones' videos up to ${result.maxSpreadMs.toFixed(0)} ms apart during the crossing`;
  expect(percentile(e, 50), why).toBeLessThanOrEqual(0.005);
  expect(percentile(e, 99), why).toBeLessThanOrEqual(0.015);
  for (const slot of slots) {
    const mine = result.errors.filter((x) => x.pose.pose.cameras?.includes(slot)).map((x) => x.errorM);
    expect(mine.length, `${slot}: poses`).toBeGreaterThan(10);
    expect(percentile(mine, 50), `${slot}: median (${why})`).toBeLessThanOrEqual(0.005);
    expect(percentile(mine, 99), `${slot}: p99 (${why})`).toBeLessThanOrEqual(0.015);
  }
}

/** World error per camera (poses it took part in): median and p99, m. */
export function worldErrorBySlot(result: ScenarioResult, slots: string[]): Record<string, { n: number; median: number; p99: number }> {
  return Object.fromEntries(
    slots.map((slot) => {
      const mine = result.errors.filter((x) => x.pose.pose.cameras?.includes(slot)).map((x) => x.errorM);
      return [slot, { n: mine.length, median: percentile(mine, 50), p99: percentile(mine, 99) }];
    }),
  );
}

/**
 * The hub's lag of each phone behind the least late one (CameraInfo.lag, from the overlaps) matches how far its video
 * played behind during the crossing: within 20 ms of the range it took (a file player can fall further behind midway).
 */
export function expectLagsMeasured(result: ScenarioResult, withinMs = 20): void {
  for (const [slot, [lo, hi]] of Object.entries(result.playbackDelayRangeMs)) {
    const hub = result.hubLag[slot];
    expect(hub, `${slot}: the hub has a lag estimate`).not.toBeNull();
    const off = hub!.ms < lo ? lo - hub!.ms : hub!.ms > hi ? hub!.ms - hi : 0;
    expect(off, `${slot}: hub ${hub!.ms.toFixed(1)} ms vs video ${lo.toFixed(0)}–${hi.toFixed(0)} ms behind`).toBeLessThanOrEqual(withinMs);
  }
}

/** Every hand-off resumed the next phone in time; each phone processed about what the policy needs and was paused while idle. */
export function expectHandoffFrames(checks: HandoffCheck[], minEntries: number): void {
  const entries = checks.flatMap((c) => c.entries);
  expect(entries.length).toBeGreaterThanOrEqual(minEntries);
  for (const e of entries) expect(e.resumedBeforeExit, `resumed before target ${e.target} left ${e.fromSlot}`).toBe(true);
  for (const c of checks) {
    // never fewer frames than the target spends wholly in view (a few may be lost to the busy machine)...
    expect(c.processed, `${c.slot} processed`).toBeGreaterThanOrEqual(0.85 * c.inView);
    // ...and not many more than the policy needs (a pause or resume takes a frame or two to arrive)
    expect(c.processed, `${c.slot} processed`).toBeLessThanOrEqual(1.1 * c.needed + 30);
    if (c.frames - c.needed >= 30) expect(c.pausedWhenIdle, `${c.slot} paused while idle`).toBeGreaterThanOrEqual(0.75);
  }
}
