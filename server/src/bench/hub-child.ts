// The hub under test, alone in its own process so its CPU and memory are measured apart from the load generator.
// Added latency = a detections message's receipt (the ws 'message' event of the camera socket) → the ws.send of the
// first `poses` message to the all-targets robot after it (which carries its pose: that robot gets every target).
// The hooks wrap ws's WebSocket prototype and the coordinator port, so they time any hub version the same way:
// BENCH_HUB_DIR=<another checkout> runs that checkout's hub (the bench's --baseline).
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { monitorEventLoopDelay } from 'node:perf_hooks';
import { fileURLToPath, pathToFileURL } from 'node:url';
import WebSocket from 'ws';
import type { CoordinatorInit, CoordinatorPort } from '../coord/port.ts';
import type { createHub as CreateHub } from '../index.ts';

const hubDir = resolve(process.env.BENCH_HUB_DIR ?? fileURLToPath(new URL('../../..', import.meta.url)));
const { createHub } = (await import(pathToFileURL(join(hubDir, 'server/src/index.ts')).href)) as { createHub: typeof CreateHub };
// The port's file: server/src/coordination.ts before the one-port refactor (baselines), server/src/coord/port.ts since.
const portFile = existsSync(join(hubDir, 'server/src/coordination.ts')) ? 'server/src/coordination.ts' : 'server/src/coord/port.ts';
const { createCoordinator } = (await import(pathToFileURL(join(hubDir, portFile)).href)) as {
  createCoordinator: (i: CoordinatorInit) => CoordinatorPort;
};

const dataDir = mkdtempSync(join(tmpdir(), 'roundel-bench-'));
const adminToken = 'bench-admin-token-0123456789';
const readToken = 'bench-read-token-0123456789';

let addedMs: number[] = [];
let messages0 = 0;
let measuring = false;
/** performance.now() of the ws 'message' event being handled right now. */
let receivedPerf = 0;
/** Receipt times of detections that produced poses not yet sent to the tracked robot. */
const unsent: number[] = [];
let trackedRobot: WebSocket | null = null;
const seen = new WeakSet<WebSocket>();

type Proto = {
  emit(this: WebSocket, event: string | symbol, ...args: unknown[]): boolean;
  send(this: WebSocket, data: unknown, ...rest: unknown[]): void;
};
const proto = WebSocket.prototype as unknown as Proto;
const emit0 = proto.emit;
proto.emit = function (event, ...args) {
  if (event === 'message') {
    receivedPerf = performance.now();
    if (!seen.has(this)) {
      // The first message of a socket is its hello: the first robot is the bench's all-targets robot.
      seen.add(this);
      try {
        if (trackedRobot === null && (JSON.parse(String(args[0])) as { role?: string }).role === 'robot') trackedRobot = this;
      } catch {
        /* not JSON: the hub will refuse it */
      }
    }
  }
  return emit0.call(this, event, ...args);
};
const send0 = proto.send;
proto.send = function (data, ...rest) {
  if (this === trackedRobot && unsent.length > 0 && typeof data === 'string' && data.startsWith('{"type":"poses"')) {
    const t = performance.now();
    if (measuring) for (const r of unsent) addedMs.push(t - r);
    unsent.length = 0;
  }
  return send0.call(this, data, ...rest);
};

function timed(init: CoordinatorInit): CoordinatorPort {
  const inner = createCoordinator(init);
  return {
    ...inner,
    onDetections(slot, msg, receiveTimeMs) {
      const out = inner.onDetections(slot, msg, receiveTimeMs);
      if (out.poses.length) unsent.push(receivedPerf);
      return out;
    },
  };
}

const pct = (xs: number[], p: number) => (xs.length ? xs[Math.min(xs.length - 1, Math.floor((p / 100) * xs.length))] : NaN);

createHub({
  port: 0,
  host: '127.0.0.1',
  dataDir,
  adminToken,
  readToken,
  logLevel: 'error',
  tls: process.env.BENCH_TLS !== '0',
  cameraRatePerS: 1000,
  consumerRatePerS: 1000,
  maxBufferedBytes: 64 * 1024 * 1024,
  coordinator: timed,
})
  .then((hub) => {
    let cpu0 = process.cpuUsage();
    let t0 = process.hrtime.bigint();
    const loop = monitorEventLoopDelay({ resolution: 1 });
    process.on('message', async (m: { type: string }) => {
      if (m.type === 'mark') {
        cpu0 = process.cpuUsage();
        t0 = process.hrtime.bigint();
        addedMs = [];
        messages0 = hub.stats.messagesIn;
        unsent.length = 0;
        measuring = true;
        loop.reset();
        loop.enable();
        process.send!({ type: 'marked' });
      } else if (m.type === 'usage') {
        measuring = false;
        loop.disable();
        const cpu = process.cpuUsage(cpu0);
        const wallUs = Number(process.hrtime.bigint() - t0) / 1000;
        const mem = process.memoryUsage();
        const h = addedMs.sort((a, b) => a - b);
        process.send!({
          type: 'usage',
          cpuPct: (100 * (cpu.user + cpu.system)) / wallUs,
          cpuUsPerMessage: (cpu.user + cpu.system) / Math.max(1, hub.stats.messagesIn - messages0),
          messages: hub.stats.messagesIn - messages0,
          rss: mem.rss,
          heapUsed: mem.heapUsed,
          stats: hub.stats,
          handlerP50: pct(h, 50),
          handlerP99: pct(h, 99),
          handlerCount: h.length,
          loopP50: loop.percentile(50) / 1e6,
          loopP99: loop.percentile(99) / 1e6,
        });
      } else if (m.type === 'close') {
        await hub.close();
        rmSync(dataDir, { recursive: true, force: true });
        process.exit(0);
      }
    });
    process.send!({ type: 'ready', wsUrl: hub.wsUrl, adminToken, readToken });
  })
  .catch((e: Error) => {
    process.send!({ type: 'failed', message: e.message });
    process.exit(1);
  });
