// kill -9 during a recording: the hub runs as a child process and is SIGKILLed; on the next start the MCAP opens in
// @mcap/core's indexed reader with every pose but those of the last second, and the CSV holds the same poses.
import { spawn, type ChildProcess } from 'node:child_process';
import { readFileSync, readdirSync, rmSync, statSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { McapIndexedReader } from '@mcap/core';
import { afterEach, describe, expect, it } from 'vitest';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import { joinToken } from '@roundel/server';
import { TestClient, detections, sleep, startHub, tempDir, type Msg } from './hub-helpers.ts';
import { mcapChunkSpans, mcapMessages } from './hub-outputs.ts';

const repo = resolve(new URL('..', import.meta.url).pathname);
/** Seconds of recording before the kill (the scenario is 30; ROUNDEL_KILL_TEST_S=30 runs exactly that). */
const RECORD_S = Number(process.env.ROUNDEL_KILL_TEST_S ?? 12);

let child: ChildProcess | undefined;
const dirs: string[] = [];
afterEach(() => {
  if (child && child.exitCode === null && child.signalCode === null) child.kill('SIGKILL');
  child = undefined;
  for (const d of dirs.splice(0)) rmSync(d, { recursive: true, force: true });
});

/** Starts `npm start`'s entry point in a child process on a free port; resolves with its port and tokens once it listens. */
function spawnHub(dataDir: string): Promise<{ port: number; adminToken: string; readToken: string }> {
  return new Promise((resolvePromise, reject) => {
    child = spawn(
      process.execPath,
      ['--import', 'tsx', 'server/src/main.ts', '--port', '0', '--host', '127.0.0.1', '--data', dataDir, '--no-qr', '--log-level', 'warn'],
      { cwd: repo, stdio: ['ignore', 'pipe', 'pipe'] },
    );
    let out = '';
    const timer = setTimeout(() => reject(new Error(`hub did not start: ${out}`)), 30_000);
    child.stdout!.on('data', (c) => {
      out += String(c);
      const admin = /\/dashboard\/\?token=([A-Za-z0-9_-]+)/.exec(out);
      const ros = /:(\d+)\/rosbridge\?token=([A-Za-z0-9_-]+)/.exec(out);
      if (admin && ros) {
        clearTimeout(timer);
        resolvePromise({ port: Number(ros[1]), adminToken: admin[1], readToken: ros[2] });
      }
    });
    child.stderr!.on('data', (c) => {
      out += String(c);
    });
    child.on('exit', (code, sig) => reject(new Error(`hub exited (${code ?? sig}): ${out}`)));
  });
}

async function hello(url: string, m: Record<string, unknown>): Promise<TestClient> {
  const c = await TestClient.open(url, { caCert: null, tls: true });
  c.send({ type: 'hello', protocolVersion: PROTOCOL_VERSION, ...m });
  const w = await c.next((x) => x.type === 'welcome' || x.type === 'error');
  if (w.type !== 'welcome') throw new Error(`refused: ${JSON.stringify(w)}`);
  return c;
}

const key = (p: { targetId: string; position: number[] }) => `${p.targetId}:${p.position.join(',')}`;

describe('a crash during a recording', () => {
  it(`kill -9 ${RECORD_S} s into a recording: after restart the MCAP opens with all but the last second and the CSV agrees`, async () => {
    const dataDir = tempDir();
    dirs.push(dataDir);
    const h = await spawnHub(dataDir);
    const wsUrl = `wss://127.0.0.1:${h.port}/ws`;
    const secret = (JSON.parse(readFileSync(join(dataDir, 'tokens.json'), 'utf8')) as { joinSecret: string }).joinSecret;
    const dash = await hello(wsUrl, { role: 'dashboard', token: h.adminToken });
    const robot = await hello(wsUrl, { role: 'robot', token: h.readToken });
    const cam = await hello(wsUrl, { role: 'camera', token: joinToken(secret, 'r0c0'), slot: 'r0c0', deviceId: 'crash-cam' });
    dash.send({ type: 'recording', action: 'start', formats: ['csv', 'mcap'] });
    await dash.next((m) => m.type === 'ack' && m.ref === 'recording');
    let frame = 0;
    const t0 = Date.now();
    while (Date.now() - t0 < RECORD_S * 1000) {
      const x = 0.3 * Math.sin((Date.now() - t0) / 700);
      cam.send(detections(frame++, [x, -0.2, 2]));
      await sleep(33);
    }
    child!.kill('SIGKILL');
    const killMs = Date.now();
    await new Promise((r) => child!.once('exit', r));
    const received = robot.messages.filter((m: Msg) => m.type === 'poses') as unknown as {
      timeMs: number;
      targets: { targetId: string; position: number[] }[];
    }[];
    const older = received.filter((m) => m.timeMs < killMs - 1000).flatMap((m) => m.targets);
    expect(older.length).toBeGreaterThan(RECORD_S * 20);

    // Next start: the recording is repaired before the hub listens.
    const stderr: string[] = [];
    const write = process.stderr.write.bind(process.stderr);
    process.stderr.write = ((c: string) => (stderr.push(String(c)), true)) as typeof process.stderr.write;
    const hub = await startHub({ dataDir, tls: false }).finally(() => {
      process.stderr.write = write;
    });
    try {
      expect(stderr.join('')).toMatch(
        /recording roundel-.*\.mcap was interrupted .*repaired it with \d+ messages, and rewrote its CSV with the same \d+ poses/,
      );
      expect(hub.recoveredRecordings).toHaveLength(1);
      const dir = join(dataDir, 'recordings');
      const files = readdirSync(dir).sort();
      expect(files.filter((f) => f.endsWith('.interrupted'))).toHaveLength(2);
      const mcapFile = join(
        dir,
        files.find((f) => f.endsWith('.mcap'))!,
      );
      const mcap = await mcapMessages(mcapFile, McapIndexedReader);
      const recorded = mcap
        .filter((m) => m.topic === '/roundel/poses')
        .flatMap((m) => (JSON.parse(m.json) as { targets: { targetId: string; position: number[] }[] }).targets);
      const inMcap = new Set(recorded.map(key));
      const missing = older.filter((p) => !inMcap.has(key(p)));
      const lastMs = Number(mcap.at(-1)!.logTime / 1_000_000n);
      console.log(
        `[crash] recorded ${RECORD_S} s, killed; robot had ${received.length} poses messages (${older.length} poses older than 1 s); repaired MCAP: ${mcap.length} messages, ${recorded.length} poses, last ${killMs - lastMs} ms before the kill; older poses missing from it: ${missing.length}`,
      );
      expect(missing).toEqual([]);
      expect(killMs - lastMs).toBeLessThan(1000 + 500);
      for (const s of await mcapChunkSpans(mcapFile, McapIndexedReader)) expect(s).toBeLessThan(1_000_000_000n);
      // The CSV holds exactly the MCAP's poses.
      const csv = readFileSync(
        join(
          dir,
          files.find((f) => f.endsWith('.csv'))!,
        ),
        'utf8',
      )
        .trim()
        .split('\n');
      expect(csv[0]).toMatch(/^time_ms,target,x,y,z/);
      const rows = csv.slice(1).map((r) => r.split(','));
      expect(rows.length).toBe(recorded.length);
      expect(new Set(rows.map((r) => `${r[1]}:${r.slice(2, 5).join(',')}`))).toEqual(inMcap);
      for (const f of files.filter((x) => /\.(csv|mcap)$/.test(x))) expect(statSync(join(dir, f)).mode & 0o777).toBe(0o600);
      // A second start finds nothing to repair.
      await hub.close();
      const again = await startHub({ dataDir, tls: false });
      expect(again.recoveredRecordings).toEqual([]);
      await again.close();
    } finally {
      await hub.close();
    }
  }, 120_000);
});
