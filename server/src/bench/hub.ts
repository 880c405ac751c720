// npm run bench:hub [-- --sizes 100,500,1000 --seconds 10 --mode both|hub|coord --plain --baseline DIR]
// N virtual cameras at 30 Hz, each seeing one moving roundel, with consumers attached. Two modes:
//  hub:   the real hub (createHub, port 0, TLS) in a child process; cameras and consumers on real sockets in this one.
//         Latency = camera socket send → pose received by a robot consumer (includes both ws stacks on loopback,
//         so it bounds the hub's receipt → send from above). CPU and memory are the hub process's alone. Added latency =
//         receipt (ws 'message') → ws.send of the poses carrying it, timed inside the hub process (hub-child.ts).
//         --baseline DIR runs each size first against the hub of another checkout (same load, same run) for ratios.
//  coord: the Coordinator in-process, fed the same messages; latency = onDetections + JSON of the poses message.
import { fork } from 'node:child_process';
import { cpus, loadavg } from 'node:os';
import { monitorEventLoopDelay } from 'node:perf_hooks';
import { fileURLToPath } from 'node:url';
import { parseArgs } from 'node:util';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import WebSocket from 'ws';
import { detections, FPS, gridFor, percentile, type Row, runCoordinator, slotOf, WARMUP_MS } from './hub-load.ts';

interface Ready {
  type: 'ready';
  wsUrl: string;
  adminToken: string;
  readToken: string;
}

/** Opens a socket and waits for `welcome`. After that, messages are parsed only if `onMessage` is given; `onRaw` gets the text. */
function connect(
  url: string,
  hello: object,
  onMessage?: (m: { type: string; [k: string]: unknown }) => void,
  onRaw?: (raw: string) => void,
): Promise<WebSocket> {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url, { rejectUnauthorized: false, perMessageDeflate: false });
    let done = false;
    ws.on('open', () => ws.send(JSON.stringify(hello)));
    ws.on('message', (data) => {
      if (done && !onMessage) {
        onRaw?.(String(data));
        return;
      }
      const raw = String(data);
      const m = JSON.parse(raw);
      if (!done && m.type === 'welcome') {
        done = true;
        resolve(ws);
      } else if (!done && m.type === 'error') {
        done = true;
        reject(new Error(`${m.code}: ${m.message}`));
      }
      onMessage?.(m);
      onRaw?.(raw);
    });
    ws.on('error', (e) => {
      if (!done) {
        done = true;
        reject(e);
      }
    });
  });
}

function request<T>(child: ReturnType<typeof fork>, msg: object, reply: string): Promise<T> {
  return new Promise((resolve) => {
    const h = (m: { type: string }) => {
      if (m.type === reply) {
        child.off('message', h);
        resolve(m as T);
      }
    };
    child.on('message', h);
    child.send(msg);
  });
}

const debug = (s: string) => {
  if (process.env.BENCH_DEBUG) console.error(`[bench] ${s}`);
};

async function runHub(n: number, seconds: number, hubDir?: string): Promise<Row> {
  const grid = gridFor(n);
  const child = fork(fileURLToPath(new URL('./hub-child.ts', import.meta.url)), [], {
    execArgv: ['--import', 'tsx', ...(process.env.BENCH_PROF ? ['--cpu-prof', `--cpu-prof-dir=${process.env.BENCH_PROF}`] : [])],
    stdio: ['ignore', 'inherit', 'inherit', 'ipc'],
    env: { ...process.env, ...(hubDir ? { BENCH_HUB_DIR: hubDir } : {}) },
  });
  child.on('exit', (code, sig) => debug(`hub process exited: ${code} ${sig}`));
  const ready = await new Promise<Ready>((resolve, reject) => {
    child.once('message', (m: Ready | { type: 'failed'; message: string }) =>
      m.type === 'ready' ? resolve(m) : reject(new Error(m.message)),
    );
    child.once('exit', (code) => reject(new Error(`hub process exited with ${code}`)));
  });
  try {
    debug(`hub ready at ${ready.wsUrl}`);
    // Dashboard: sets the grid and stays attached (default streams).
    let acked: () => void = () => {};
    const ackP = new Promise<void>((r) => {
      acked = r;
    });
    // The dashboard's messages (config, cameras, events, poses) are not parsed: only acks and errors are looked for.
    let dashLastMs = performance.now();
    const dash = await connect(
      ready.wsUrl,
      { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: ready.adminToken },
      undefined,
      (raw) => {
        dashLastMs = performance.now();
        if (raw.startsWith('{"type":"ack"') && raw.includes('"requestId":"grid"')) acked();
        if (raw.startsWith('{"type":"error"')) console.error(`dashboard got ${raw.slice(0, 300)}`);
      },
    );
    dash.send(JSON.stringify({ type: 'setGrid', requestId: 'grid', grid }));
    await ackP;
    debug('grid set');

    // Cameras.
    const cams: WebSocket[] = [];
    for (let i = 0; i < n; i += 50) {
      const batch = [];
      for (let k = i; k < Math.min(n, i + 50); k++)
        batch.push(
          connect(ready.wsUrl, {
            type: 'hello',
            protocolVersion: PROTOCOL_VERSION,
            role: 'camera',
            token: ready.adminToken,
            deviceId: `bench-${k}`,
            slot: slotOf(k, grid),
          }),
        );
      cams.push(...(await Promise.all(batch)));
    }
    debug(`${cams.length} cameras connected`);
    const slotIndex = new Map(Array.from({ length: n }, (_, i) => [slotOf(i, grid), i]));

    // Robot consumer subscribed to everything: measures latency per pose. A pose's timeMs is the hub's estimate of the
    // frame's capture time (camera clock + offset, same machine here), so it names the frame it came from.
    const pending: { captureMs: number; sentPerf: number }[][] = Array.from({ length: n }, () => []);
    const lat: number[] = [];
    let measuring = false,
      received = 0,
      unmatched = 0;
    let pongAt: ((t: number) => void) | null = null;
    const robot = await connect(
      ready.wsUrl,
      { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot', token: ready.readToken },
      (m) => {
        if (m.type === 'pong') {
          pongAt?.(performance.now());
          return;
        }
        if (m.type !== 'poses') return;
        const now = performance.now();
        for (const p of m.targets as { cameras: string[]; timeMs: number }[]) {
          const i = slotIndex.get(p.cameras[p.cameras.length - 1]);
          if (i === undefined) continue;
          const q = pending[i];
          let best = -1;
          for (let k = 0; k < q.length; k++)
            if (Math.abs(q[k].captureMs - p.timeMs) < 1000 / FPS / 2) {
              best = k;
              break;
            }
          if (best < 0) {
            unmatched++;
            continue;
          }
          const sent = q[best].sentPerf;
          q.splice(0, best + 1);
          if (measuring) {
            lat.push(now - sent);
            received++;
          }
        }
      },
    );
    robot.send(JSON.stringify({ type: 'subscribe', targets: 'all' }));
    debug('robot subscribed');
    // A second robot following one target only.
    const robot2 = await connect(ready.wsUrl, { type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'robot', token: ready.readToken });
    robot2.send(JSON.stringify({ type: 'subscribe', targets: ['t1'] }));
    // Let the hub finish the joins (it rebroadcasts config to dashboards on each) before the clock starts.
    const settleStart = performance.now();
    while (performance.now() - dashLastMs < 1000 && performance.now() - settleStart < 120_000) await new Promise((r) => setTimeout(r, 100));
    // …and until it answers pings at once three times in a row (joins also write files with fsync, which blocks it).
    for (let quick = 0; quick < 3 && performance.now() - settleStart < 180_000;) {
      const t0 = performance.now();
      const t1 = await new Promise<number>((r) => {
        pongAt = r;
        robot.send(JSON.stringify({ type: 'ping', clientTimeMs: Date.now() }));
      });
      quick = t1 - t0 < 20 ? quick + 1 : 0;
      await new Promise((r) => setTimeout(r, 200));
    }
    pongAt = null;
    debug(`settled after ${((performance.now() - settleStart) / 1000).toFixed(1)} s`);

    // 30 Hz per camera at spread phases, for 1 s warm-up + `seconds`.
    const periodMs = 1000 / FPS;
    const phase = Array.from({ length: n }, (_, i) => (((i * 7919) % 1000) / 1000) * periodMs);
    const frame = new Array<number>(n).fill(0);
    const start = performance.now();
    const epochOffset = Date.now() - start;
    let lateSends = 0,
      sent = 0;
    const loadCpu0 = process.cpuUsage();
    const load0 = loadavg()[0];
    await new Promise<void>((resolve) => {
      let marked = false;
      const pump = () => {
        const now = performance.now();
        const el = now - start;
        if (!marked && el >= WARMUP_MS) {
          marked = true;
          measuring = true;
          child.send({ type: 'mark' });
        }
        if (el >= WARMUP_MS + seconds * 1000) return resolve();
        let nextDue = Infinity;
        for (let i = 0; i < n; i++) {
          const due = phase[i] + frame[i] * periodMs;
          if (due > el) {
            if (due < nextDue) nextDue = due;
            continue;
          }
          if (el - due > periodMs) lateSends++;
          const t = performance.now();
          // Pose FIFO: each frame yields one pose of camera i's target, in order; drop entries older than 1 s (no pose came).
          const q = pending[i];
          while (q.length && t - q[0].sentPerf > 2000) q.shift();
          q.push({ captureMs: t + epochOffset, sentPerf: t });
          cams[i].send(JSON.stringify(detections(i, frame[i], t + epochOffset)));
          frame[i]++;
          const nd = phase[i] + frame[i] * periodMs;
          if (nd < nextDue) nextDue = nd;
          if (measuring) sent++;
        }
        // Sleep until the next frame is due instead of spinning (this process shares the machine with the hub).
        const wait = Math.min(nextDue, WARMUP_MS + seconds * 1000) - (performance.now() - start);
        if (wait > 1.5) setTimeout(pump, wait - 1);
        else setImmediate(pump);
      };
      pump();
    });
    const loadCpu = process.cpuUsage(loadCpu0);
    debug('run done');
    const usage = await request<{
      cpuPct: number;
      cpuUsPerMessage: number;
      messages: number;
      rss: number;
      heapUsed: number;
      stats: { droppedPoses: number; internalErrors: number };
      handlerP50: number;
      handlerP99: number;
      handlerCount: number;
      loopP50: number;
      loopP99: number;
    }>(child, { type: 'usage' }, 'usage');
    // NaN crosses the IPC channel as null.
    for (const k of ['handlerP50', 'handlerP99', 'loopP50', 'loopP99'] as const) usage[k] = usage[k] ?? NaN;
    for (const ws of [...cams, robot, robot2, dash]) ws.close();
    lat.sort((a, b) => a - b);
    const loadPct = (100 * (loadCpu.user + loadCpu.system)) / ((WARMUP_MS / 1000 + seconds) * 1e6);
    return {
      mode: `${hubDir ? `baseline hub (${hubDir})` : 'real hub'}, ${process.env.BENCH_TLS === '0' ? 'ws' : 'wss'} sockets`,
      cameras: n,
      cpuPct: usage.cpuPct,
      usPerMsg: usage.cpuUsPerMessage,
      p50: usage.handlerP50,
      p99: usage.handlerP99,
      max: NaN,
      loopLagP99: Math.max(0, usage.loopP99 - 1),
      e2eP50: percentile(lat, 50),
      e2eP99: percentile(lat, 99),
      rssMB: usage.rss / 2 ** 20,
      heapMB: usage.heapUsed / 2 ** 20,
      poses: usage.handlerCount,
      notes: `${sent} frames sent, ${usage.messages} messages received by the hub, ${received} poses matched at the robot (${unmatched} not), ${usage.stats.droppedPoses} poses dropped, ${lateSends} late sends, load generator ${loadPct.toFixed(0)}% CPU, machine load avg ${load0.toFixed(1)}`,
    };
  } finally {
    const exited = new Promise((r) => (child.exitCode !== null ? r(null) : child.once('exit', r)));
    if (child.connected) child.send({ type: 'close' });
    await exited;
  }
}

async function main(): Promise<void> {
  const { values } = parseArgs({
    options: {
      sizes: { type: 'string' },
      seconds: { type: 'string' },
      mode: { type: 'string' },
      plain: { type: 'boolean' },
      baseline: { type: 'string' },
    },
  });
  // --plain: the hub without TLS (ws://), to separate TLS cost from the hub's own.
  if (values.plain) process.env.BENCH_TLS = '0';
  const sizes = (values.sizes ?? '100,500,1000').split(',').map(Number);
  if (!sizes.every((s) => Number.isInteger(s) && s >= 1 && s <= 1024))
    throw new Error(`--sizes must be integers 1..1024, got ${values.sizes}`);
  const seconds = Number(values.seconds ?? 10);
  if (!(seconds >= 1 && seconds <= 600)) throw new Error(`--seconds must be 1..600, got ${values.seconds}`);
  const mode = values.mode ?? 'both';
  if (!['both', 'hub', 'coord'].includes(mode)) throw new Error(`--mode must be both, hub or coord, got ${mode}`);
  // How late an idle process's timers fire on this machine right now (other load shows up here, not in the hub).
  const idle = monitorEventLoopDelay({ resolution: 1 });
  idle.enable();
  await new Promise((r) => setTimeout(r, 2000));
  idle.disable();
  const idleLag = `idle-process event-loop lag p50 ${Math.max(0, idle.percentile(50) / 1e6 - 1).toFixed(1)} ms, p99 ${Math.max(0, idle.percentile(99) / 1e6 - 1).toFixed(1)} ms, max ${(idle.max / 1e6).toFixed(0)} ms; load average ${loadavg()[0].toFixed(1)}`;
  console.error(`machine before the runs: ${idleLag}`);
  const rows: Row[] = [];
  for (const n of sizes) {
    if (mode !== 'hub') {
      rows.push(runCoordinator(n, seconds));
      report(rows[rows.length - 1]);
    }
    // --baseline DIR: the same run against another checkout's hub first (e.g. a copy made before a change), for ratios.
    if (mode !== 'coord' && values.baseline) {
      rows.push(await runHub(n, seconds, values.baseline));
      report(rows[rows.length - 1]);
    }
    if (mode !== 'coord') {
      rows.push(await runHub(n, seconds));
      report(rows[rows.length - 1]);
    }
  }
  console.log(
    `\nmachine: ${cpus().length} cores; before the runs ${idleLag}; load average at the end ${loadavg()
      .map((x) => x.toFixed(1))
      .join(' ')} (1/5/15 min)`,
  );
  console.log(
    `\nhub bench: ${seconds} s per run at ${FPS} Hz per camera, one target per camera, 1 dashboard + 2 robots attached (hub mode)\n`,
  );
  const f = (x: number, d = 3) => (Number.isFinite(x) ? x.toFixed(d) : 'n/a');
  console.log(
    '| mode | cameras | hub CPU % (1 core = 100) | hub CPU µs per message | added p50 ms | added p99 ms | event-loop lag p99 ms | end-to-end p50 ms | end-to-end p99 ms | RSS MB | heap MB | poses | notes |',
  );
  console.log('|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|');
  for (const r of rows)
    console.log(
      `| ${r.mode} | ${r.cameras} | ${r.cpuPct.toFixed(1)} | ${f(r.usPerMsg, 0)} | ${f(r.p50)} | ${f(r.p99)} | ${f(r.loopLagP99, 1)} | ${f(r.e2eP50, 1)} | ${f(r.e2eP99, 1)} | ${r.rssMB.toFixed(0)} | ${r.heapMB.toFixed(0)} | ${r.poses} | ${r.notes} |`,
    );
  console.log(`
Goal: 500 cameras with p99 ≤ 5 ms on one core.
added (hub mode) = receipt of a detections message in the hub (ws 'message' event) → ws.send of the poses message carrying
its pose to the all-targets robot, measured in the hub process; in coordinator-only mode onDetections + JSON of the poses message. Waiting before the handler runs shows
as event-loop lag (monitorEventLoopDelay p99 minus its 1 ms resolution). end-to-end = camera socket send → robot
receives the pose, both in the load-generator process (includes its own scheduling and both ws/TLS stacks).`);
}

function report(r: Row): void {
  console.error(
    `${r.mode} ${r.cameras}: cpu ${r.cpuPct.toFixed(1)}% (${r.usPerMsg.toFixed(0)} µs/message) added p50 ${r.p50.toFixed(3)} p99 ${r.p99.toFixed(3)} ms, loop lag p99 ${r.loopLagP99.toFixed(1)} ms, e2e p50 ${r.e2eP50.toFixed(1)} p99 ${r.e2eP99.toFixed(1)} ms, rss ${r.rssMB.toFixed(0)} MB (${r.notes})`,
  );
}

main().then(
  () => process.exit(0),
  (e: Error) => {
    console.error(`bench:hub: ${e.message}`);
    process.exit(1);
  },
);
