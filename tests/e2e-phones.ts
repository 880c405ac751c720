// End-to-end phones: the apps built for the pages, one Chromium per simulated phone (own profile, own fake-camera
// .y4m, own slot's join URL) with a passive frame-stamp reader (a clone of the camera track), so every frame's capture
// time is known together with the scene frame it shows; the fake camera's file player kept on time.
import { execFileSync } from 'node:child_process';
import { existsSync, readdirSync, readFileSync, statSync } from 'node:fs';
import { setPriority } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { FRAME_STAMP } from '@roundel/scene';
import { CaptureClock } from '../apps/camera/src/worker/capture-clock.ts';
import { CHROMIUM_ARGS } from './browser-helpers.ts';

export const root = fileURLToPath(new URL('..', import.meta.url));
export const CHROMIUM = '/usr/bin/chromium';

/** Newest modification time under `dir` (ms), skipping node_modules, dist and build output. */
function newestMtimeMs(dir: string): number {
  let t = 0;
  for (const e of readdirSync(dir, { withFileTypes: true })) {
    if (e.name === 'node_modules' || e.name === 'dist' || e.name === 'build' || e.name.startsWith('.')) continue;
    const p = join(dir, e.name);
    t = Math.max(t, e.isDirectory() ? newestMtimeMs(p) : statSync(p).mtimeMs);
  }
  return t;
}

/** The app's assets hold exactly the detector wasm just built. */
function bundlesWasm(assets: string): boolean {
  const wasm = readFileSync(join(root, 'packages', 'detector', 'build', 'detector.wasm'));
  return existsSync(assets) && readdirSync(assets).some((f) => f.endsWith('.wasm') && readFileSync(join(assets, f)).equals(wasm));
}

/**
 * Builds what the pages need (a clean checkout has neither the wasm nor the app builds): the wasm always (it is quick
 * and the detector changes), each app only when its dist is older than its sources or the packages it bundles.
 */
export function buildApps(): void {
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  const packages = ['protocol', 'geometry', 'detector', 'client'].map((p) => newestMtimeMs(join(root, 'packages', p)));
  for (const app of ['camera', 'dashboard']) {
    const index = join(root, 'apps', app, 'dist', 'index.html');
    const built = existsSync(index) ? statSync(index).mtimeMs : 0;
    const upToDate =
      built > Math.max(newestMtimeMs(join(root, 'apps', app)), ...packages) &&
      (app !== 'camera' || bundlesWasm(join(root, 'apps', app, 'dist', 'assets')));
    if (upToDate) continue;
    execFileSync('npm', ['run', '--silent', 'build', '-w', `@roundel/${app}`], { cwd: root, stdio: 'ignore' });
  }
}

// ---------------------------------------------------------------- page-side frame-stamp reader

/**
 * Wraps getUserMedia: the returned camera track is cloned and the clone read on the page with a
 * MediaStreamTrackProcessor; each frame's chroma stamp (scene frame index), VideoFrame timestamp (µs, Chromium's
 * capture clock) and arrival time (performance.now()) are kept in `__stamps`. The clone stops with the app's track. The
 * clone has its own frame-rate constraints, so it sees every frame even while the app runs its track at 5 fps (paused).
 */
function stampReaderScript(): string {
  const cells = FRAME_STAMP.bits,
    row = FRAME_STAMP.sampleRow;
  return `(() => {
  const w = window; w.__stamps = []; w.__presented = []; w.__stampErrors = []; w.__gum = 0;
  const md = navigator.mediaDevices; if (!md || !md.getUserMedia) return;
  const orig = md.getUserMedia.bind(md);
  const check = (i) => ((i & 0xff) ^ ((i >> 8) & 0xff) ^ 0xa5) & 0xff;
  md.getUserMedia = async (c) => {
    const s = await orig(c);
    const gen = ++w.__gum;
    const track = s.getVideoTracks()[0];
    if (!track || !w.MediaStreamTrackProcessor) return s;
    const clone = track.clone();
    const stop = track.stop.bind(track);
    track.stop = () => { clone.stop(); stop(); };
    const reader = new w.MediaStreamTrackProcessor({ track: clone, maxBufferSize: 8 }).readable.getReader();
    // the clone's presented frames (mediaTime, captureTime): the exact capture clock (capture-clock.ts)
    const v = document.createElement('video'); v.muted = true; v.playsInline = true; v.srcObject = new MediaStream([clone]);
    v.style.cssText = 'position:fixed;left:0;top:0;width:2px;height:2px;opacity:0.01;pointer-events:none';
    (document.body || document.documentElement).appendChild(v);
    v.play().catch(() => {});
    if (v.requestVideoFrameCallback) {
      const cb = (now, m) => { if (m.captureTime !== undefined) w.__presented.push([m.mediaTime, performance.timeOrigin + m.captureTime, gen]); v.requestVideoFrameCallback(cb); };
      v.requestVideoFrameCallback(cb);
    }
    (async () => {
      let buf = new Uint8Array(0);
      for (;;) {
        let f;
        try { const r = await reader.read(); if (r.done) break; f = r.value; } catch (e) { w.__stampErrors.push(String(e)); break; }
        const at = performance.now();
        try {
          const rect = { x: 0, y: 0, width: f.visibleRect.width, height: 8 };
          const n = f.allocationSize({ rect }); if (buf.length < n) buf = new Uint8Array(n);
          const layout = await f.copyTo(buf, { rect });
          const cw = Math.floor((f.visibleRect.width / 2) / ${cells});
          const u = layout[1]; let bits = 0;
          for (let b = 0; b < ${cells}; b++) if (buf[u.offset + u.stride * ${row} + b * cw + (cw >> 1)] > 128) bits |= 1 << b;
          const idx = bits & 0xffff;
          w.__stamps.push([f.timestamp, (bits >>> 16) === check(idx) ? idx : -1, at, gen]);
        } catch (e) { w.__stampErrors.push(String(e)); }
        f.close();
      }
    })();
    return s;
  };
})()`;
}

// ---------------------------------------------------------------- phones

export interface PhoneFrame {
  index: number;
  captureEpochMs: number;
  gen: number;
}

export class Phone {
  /** Frames seen by the stamp reader, oldest first, with their capture time on the epoch clock. */
  frames: (PhoneFrame & { ts: number })[] = [];
  private clocks = new Map<number, CaptureClock>();
  private pulled = 0;
  private pulledPresented = 0;
  stampErrors: string[] = [];
  constructor(
    readonly slot: string,
    readonly context: BrowserContext,
    readonly page: Page,
    readonly profileDir: string,
  ) {}

  /**
   * Pulls new stamps from the page; VideoFrame timestamps (capture clock) are mapped to the epoch by the capture clock
   * of their generation (the camera app's own, capture-clock.ts: the preview's presented frames paired with the stamps,
   * else the smallest arrival delay), all frames re-mapped when it changes.
   */
  async pull(): Promise<void> {
    const r = (await this.page.evaluate(
      `({ s: __stamps.slice(${this.pulled}), p: __presented.slice(${this.pulledPresented}), o: performance.timeOrigin, e: __stampErrors.slice(0, 5) })`,
    )) as { s: [number, number, number, number][]; p: [number, number, number][]; o: number; e: string[] };
    this.stampErrors = r.e;
    this.pulled += r.s.length;
    this.pulledPresented += r.p.length;
    const clockOf = (gen: number) => {
      let c = this.clocks.get(gen);
      if (!c) this.clocks.set(gen, (c = new CaptureClock()));
      return c;
    };
    for (const [ts, , at, gen] of r.s) clockOf(gen).noteArrival(ts, r.o + at);
    for (const [m, cap, gen] of r.p) clockOf(gen).notePresented([[m, cap]]);
    const conv = (ts: number, gen: number) => ts / 1000 + (this.clocks.get(gen)?.offset()?.ms ?? NaN);
    for (const [ts, index, , gen] of r.s) if (index >= 0) this.frames.push({ index, captureEpochMs: NaN, gen, ts });
    for (const f of this.frames) f.captureEpochMs = conv(f.ts, f.gen);
  }

  /** The judge's capture clock of the current generation: where its offset comes from, and how far the quickest arrival alone would put it, ms. */
  clockReport(): { source: string; arrivalMinusPairedMs: number } | null {
    const g = this.frames.at(-1)?.gen;
    const c = g === undefined ? undefined : this.clocks.get(g);
    const o = c?.offset();
    if (!c || !o) return null;
    return { source: o.source, arrivalMinusPairedMs: c.arrivalOffsetMs()! - o.ms };
  }

  /** Frames of the current capture generation (since the last getUserMedia). */
  currentGen(): PhoneFrame[] {
    const g = this.frames.at(-1)?.gen;
    return this.frames.filter((f) => f.gen === g);
  }

  /** The frame this phone was processing at epoch time `t` (the newest captured up to 5 ms after it), or null. */
  frameAt(tEpochMs: number, gen?: number): PhoneFrame | null {
    let lo = 0,
      hi = this.frames.length - 1,
      best = -1;
    while (lo <= hi) {
      const mid = (lo + hi) >> 1;
      if (this.frames[mid].captureEpochMs <= tEpochMs + 5) {
        best = mid;
        lo = mid + 1;
      } else hi = mid - 1;
    }
    if (best < 0) return null;
    const f = this.frames[best];
    return gen === undefined || f.gen === gen ? f : null;
  }

  /** Epoch capture time of scene frame `index` in generation `gen`. */
  captureOf(index: number, gen: number): number | null {
    return this.frames.find((f) => f.gen === gen && f.index === index)?.captureEpochMs ?? null;
  }

  hooks<T = Record<string, unknown>>(expr = '__roundel'): Promise<T> {
    return this.page.evaluate(expr) as Promise<T>;
  }
}

export async function launchPhone(profileDir: string, y4m: string, slot: string, joinUrl: string): Promise<Phone> {
  const context = await chromium.launchPersistentContext(profileDir, {
    executablePath: CHROMIUM,
    headless: true,
    ignoreHTTPSErrors: true,
    viewport: { width: 480, height: 360 },
    args: [
      '--use-fake-ui-for-media-stream',
      '--use-fake-device-for-media-stream',
      `--use-file-for-fake-video-capture=${y4m}`,
      ...CHROMIUM_ARGS,
    ],
  });
  await context.addInitScript(stampReaderScript());
  const page = context.pages()[0] ?? (await context.newPage());
  page.on('pageerror', (e) => console.error(`${slot} page error: ${e.message}`));
  await page.goto(joinUrl);
  return new Phone(slot, context, page, profileDir);
}

/** Threads of the video-capture utility process(es) of the Chromium that uses `profileDir` (Linux /proc). */
function captureThreads(profileDir: string): number[] {
  const procs: { pid: number; ppid: number; cmd: string }[] = [];
  for (const d of readdirSync('/proc')) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const stat = readFileSync(`/proc/${d}/stat`, 'utf8');
      procs.push({
        pid: Number(d),
        ppid: Number(stat.slice(stat.lastIndexOf(')') + 2).split(' ')[1]),
        cmd: readFileSync(`/proc/${d}/cmdline`, 'utf8'),
      });
    } catch {
      /* gone */
    }
  }
  const browser = procs.find((p) => p.cmd.includes(`--user-data-dir=${profileDir}\0`) && !p.cmd.includes('--type='));
  if (!browser) return [];
  const tids: number[] = [];
  for (const p of procs) {
    if (p.ppid !== browser.pid || !p.cmd.includes('video_capture')) continue;
    try {
      for (const t of readdirSync(`/proc/${p.pid}/task`)) tids.push(Number(t));
    } catch {
      /* gone */
    }
  }
  return tids;
}

/**
 * Chromium's fake camera reads the file on a timer and never catches up after a late tick, so on a busy machine a
 * phone's video slowly falls behind the others (its frames then show an older scene than their capture time says: its
 * lag changes while registration collects, which no constant-lag fit can explain). The file player barely uses the
 * CPU; a raised nice value for the capture process's threads and real-time scheduling (SCHED_FIFO, low priority) for
 * its file player's thread (CaptureThread) keep its frames on time, as a phone's camera hardware does. Returns the
 * threads changed and how many players run real-time (none where the OS does not allow it).
 */
export function prioritizeCapture(run: { phones: Phone[] }, nice = -8): { threads: number; realtime: number } {
  let threads = 0,
    realtime = 0;
  for (const p of run.phones)
    for (const tid of captureThreads(p.profileDir)) {
      try {
        setPriority(tid, nice);
        threads++;
      } catch {
        /* not permitted: timing stays best effort */
      }
      let name = '';
      try {
        name = readFileSync(`/proc/${tid}/comm`, 'utf8').trim();
      } catch {
        continue; /* gone */
      }
      if (name !== 'CaptureThread') continue;
      try {
        execFileSync('chrt', ['-f', '-p', '2', String(tid)], { stdio: 'ignore' });
        realtime++;
      } catch {
        /* no chrt or not permitted */
      }
    }
  return { threads, realtime };
}
