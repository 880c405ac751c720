// The hub under test, alone in its own process so its CPU and memory are measured apart from the load generator.
// Its coordinator is the real one wrapped to time each detections message from the moment the hub hands it over
// (after JSON parse + safeParse) to the end of the message handler (poses serialised and written to every consumer).
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { monitorEventLoopDelay } from 'node:perf_hooks';
import { createCoordinator, type CoordinatorInit, type CoordinatorPort } from '../coordination.ts';
import { createHub } from '../index.ts';

const dataDir = mkdtempSync(join(tmpdir(), 'roundel-bench-'));
const adminToken = 'bench-admin-token-0123456789';
const readToken = 'bench-read-token-0123456789';

let handlerMs: number[] = [];
let measuring = false;

function timed(init: CoordinatorInit): CoordinatorPort {
  const inner = createCoordinator(init);
  return {
    ...inner,
    onDetections(slot, msg, receiveTimeMs) {
      const t0 = performance.now();
      const out = inner.onDetections(slot, msg, receiveTimeMs);
      if (measuring && out.poses.length) queueMicrotask(() => handlerMs.push(performance.now() - t0));
      return out;
    },
  };
}

const pct = (xs: number[], p: number) => (xs.length ? xs[Math.min(xs.length - 1, Math.floor((p / 100) * xs.length))] : NaN);

createHub({
  port: 0, host: '127.0.0.1', dataDir, adminToken, readToken, logLevel: 'error', tls: process.env.BENCH_TLS !== '0',
  cameraRatePerS: 1000, consumerRatePerS: 1000, maxBufferedBytes: 64 * 1024 * 1024, coordinator: timed,
})
  .then((hub) => {
    let cpu0 = process.cpuUsage();
    let t0 = process.hrtime.bigint();
    const loop = monitorEventLoopDelay({ resolution: 1 });
    process.on('message', async (m: { type: string }) => {
      if (m.type === 'mark') {
        cpu0 = process.cpuUsage();
        t0 = process.hrtime.bigint();
        handlerMs = [];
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
        const h = handlerMs.sort((a, b) => a - b);
        process.send!({
          type: 'usage', cpuPct: (100 * (cpu.user + cpu.system)) / wallUs, rss: mem.rss, heapUsed: mem.heapUsed, stats: hub.stats,
          handlerP50: pct(h, 50), handlerP99: pct(h, 99), handlerCount: h.length,
          loopP50: loop.percentile(50) / 1e6, loopP99: loop.percentile(99) / 1e6,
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
