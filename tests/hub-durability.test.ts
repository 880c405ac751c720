// Durability: corrupt tokens.json / grid.json / slots.json each leave the printed QR codes and the slot assignments
// working; recordings are 0600 in chunks under a second; connections that never finish TLS and HTTP are closed.
import { readFileSync, rmSync, statSync, writeFileSync, readdirSync } from 'node:fs';
import { connect as netConnect } from 'node:net';
import { connect as tlsConnect } from 'node:tls';
import { join } from 'node:path';
import { McapIndexedReader } from '@mcap/core';
import { afterEach, describe, expect, it } from 'vitest';
import { connect, connectCamera, connectDashboard, detections, sleep, startHub, tempDir, type TestHub } from './hub-helpers.ts';
import { mcapChunkSpans } from './hub-outputs.ts';

const dirs: string[] = [];
afterEach(() => {
  for (const d of dirs.splice(0)) rmSync(d, { recursive: true, force: true });
});

/** Starts a hub on `dataDir`, returning what it wrote to stderr while starting. */
async function startCapturing(dataDir: string): Promise<{ hub: TestHub; stderr: string }> {
  const lines: string[] = [];
  const write = process.stderr.write.bind(process.stderr);
  process.stderr.write = ((c: string) => (lines.push(String(c)), true)) as typeof process.stderr.write;
  try {
    return { hub: await startHub({ dataDir, tls: false }), stderr: lines.join('') };
  } finally {
    process.stderr.write = write;
  }
}

/** A hub with a 1 × 4 grid and a phone in r0c3; what was printed: the QR tokens and the read token. */
async function setUp() {
  const dataDir = tempDir();
  dirs.push(dataDir);
  const hub = await startHub({ dataDir, tls: false });
  const d = await connectDashboard(hub);
  d.send({ type: 'setGrid', requestId: 'g', grid: { rows: 1, cols: 4, spacingM: [1, 1] } });
  await d.next((m) => m.type === 'ack' && m.ref === 'setGrid');
  d.close();
  const cam = await connectCamera(hub, 'phone-r0c3', 'r0c3');
  cam.close();
  const printed = { r0c3: hub.joinToken('r0c3'), any: hub.joinToken('any'), read: hub.readToken, admin: hub.adminToken };
  await hub.close();
  return { dataDir, printed };
}

async function stillWorks(hub: TestHub, printed: { r0c3: string; any: string; read: string; admin: string }) {
  // The printed QR codes open their slots; the phone gets its slot back with the any code; the robots' token works.
  const back = await connect(hub, { role: 'camera', token: printed.any, deviceId: 'phone-r0c3' });
  expect(back.messages[0]).toMatchObject({ type: 'welcome', slot: 'r0c3' });
  back.close();
  await back.waitClosed();
  const bySlot = await connect(hub, { role: 'camera', token: printed.r0c3, slot: 'r0c3', deviceId: 'phone-r0c3' });
  expect(bySlot.messages[0]).toMatchObject({ slot: 'r0c3' });
  bySlot.close();
  (await connect(hub, { role: 'robot', token: printed.read })).close();
  (await connect(hub, { role: 'dashboard', token: printed.admin })).close();
}

describe('corrupt data files', () => {
  for (const file of ['tokens.json', 'grid.json', 'slots.json']) {
    it(`a truncated ${file}: the hub starts, says it restored the backup, and the printed QR codes and slot assignments still work`, async () => {
      const { dataDir, printed } = await setUp();
      const text = readFileSync(join(dataDir, file), 'utf8');
      writeFileSync(join(dataDir, file), text.slice(0, text.length >> 1));
      const { hub, stderr } = await startCapturing(dataDir);
      try {
        expect(stderr).toMatch(
          new RegExp(
            `${file.replace('.', '\\.')} is corrupt .*kept it as .*${file.replace('.', '\\.')}\\.corrupt-.*restored it from its backup`,
          ),
        );
        expect(hub.corruptFiles).toEqual([expect.objectContaining({ name: file, restoredFrom: join(dataDir, `${file}.bak`) })]);
        expect(JSON.parse(readFileSync(join(dataDir, file), 'utf8'))).toEqual(JSON.parse(text));
        await stillWorks(hub, printed);
      } finally {
        await hub.dispose({ keepData: true });
      }
    });
  }

  it('grid.json and its backup both corrupt: the default grid grows so that every slot assignment survives', async () => {
    const { dataDir, printed } = await setUp();
    writeFileSync(join(dataDir, 'grid.json'), '{"rows": 1,');
    writeFileSync(join(dataDir, 'grid.json.bak'), '');
    const { hub, stderr } = await startCapturing(dataDir);
    try {
      expect(stderr).toMatch(/default grid was made 2 × 4 so that the slot assignments in slots\.json still fit/);
      await stillWorks(hub, printed);
    } finally {
      await hub.dispose({ keepData: true });
    }
  });

  it('tokens.json and its backup both corrupt: new tokens, and the hub says loudly that every QR code changed', async () => {
    const { dataDir, printed } = await setUp();
    writeFileSync(join(dataDir, 'tokens.json'), '{');
    writeFileSync(join(dataDir, 'tokens.json.bak'), '{"adminToken": 5}');
    const { hub, stderr } = await startCapturing(dataDir);
    try {
      expect(stderr).toMatch(/tokens\.json and its backup are corrupt: made NEW tokens\. EVERY join QR code printed before is now invalid/);
      expect(hub.joinToken('r0c3')).not.toBe(printed.r0c3);
      await expect(connect(hub, { role: 'robot', token: printed.read })).rejects.toMatchObject({ code: 'badToken' });
      // Slot assignments are kept: with a new QR code the phone still gets its slot.
      const cam = await connect(hub, { role: 'camera', token: hub.joinToken('any'), deviceId: 'phone-r0c3' });
      expect(cam.messages[0]).toMatchObject({ slot: 'r0c3' });
      cam.close();
      // Deleted without a backup on a used data directory: just as loud.
      await hub.close();
      rmSync(join(dataDir, 'tokens.json'));
      rmSync(join(dataDir, 'tokens.json.bak'));
      const again = await startCapturing(dataDir);
      expect(again.stderr).toMatch(/tokens\.json and its backup are missing: made NEW tokens\. EVERY join QR code/);
      await again.hub.close();
    } finally {
      await hub.close();
    }
  });
});

describe('recordings', () => {
  it('are written 0600, in MCAP chunks spanning less than a second', async () => {
    const hub = await startHub({ tls: false });
    try {
      const d = await connectDashboard(hub);
      d.send({ type: 'recording', action: 'start', formats: ['csv', 'mcap'] });
      await d.next((m) => m.type === 'ack' && m.ref === 'recording');
      const cam = await connectCamera(hub, 'rec-cam', 'r0c0');
      for (let i = 0; i < 100; i++) {
        cam.send(detections(i));
        await sleep(30);
      }
      d.send({ type: 'recording', action: 'stop' });
      await d.nextNew((m) => m.type === 'ack' && m.ref === 'recording');
      const dir = join(hub.dataDir, 'recordings');
      const files = readdirSync(dir);
      expect(files).toHaveLength(2);
      for (const f of files) expect((statSync(join(dir, f)).mode & 0o777).toString(8), f).toBe('600');
      expect((statSync(dir).mode & 0o777).toString(8)).toBe('700');
      const spans = await mcapChunkSpans(
        join(
          dir,
          files.find((f) => f.endsWith('.mcap'))!,
        ),
        McapIndexedReader,
      );
      expect(spans.length).toBeGreaterThanOrEqual(3);
      for (const s of spans) expect(s).toBeLessThan(1_000_000_000n);
      cam.close();
      d.close();
    } finally {
      await hub.dispose();
    }
  });
});

describe('connections that never finish', () => {
  it('TCP without TLS, TLS without HTTP and half a request are all closed after helloTimeoutMs; real requests still work', async () => {
    const hub = await startHub({ helloTimeoutMs: 400 });
    try {
      const t0 = Date.now();
      const closedAt: Promise<number>[] = [];
      for (let i = 0; i < 100; i++) {
        const s = netConnect(hub.port, '127.0.0.1');
        s.on('error', () => undefined);
        closedAt.push(new Promise((r) => s.on('close', () => r(Date.now() - t0))));
      }
      for (let i = 0; i < 40; i++) {
        const s = tlsConnect({ port: hub.port, host: '127.0.0.1', ca: hub.caCert ?? undefined, servername: 'localhost' });
        s.on('error', () => undefined);
        if (i % 2) s.on('secureConnect', () => s.write('GET /healthz HTTP/1.1\r\nHost: localhost\r\n'));
        closedAt.push(new Promise((r) => s.on('close', () => r(Date.now() - t0))));
      }
      const times = await Promise.all(closedAt);
      console.log(`[timeouts] 140 idle connections closed after ${Math.min(...times)}–${Math.max(...times)} ms (helloTimeoutMs 400)`);
      expect(Math.min(...times)).toBeGreaterThanOrEqual(350);
      expect(Math.max(...times)).toBeLessThan(3000);
      const ok = await new Promise<number>((resolve, reject) => {
        const s = tlsConnect({ port: hub.port, host: '127.0.0.1', ca: hub.caCert ?? undefined, servername: 'localhost' }, () =>
          s.write('GET /healthz HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n'),
        );
        let body = '';
        s.on('data', (c) => (body += String(c)));
        s.on('end', () => resolve(Number(/^HTTP\/1\.1 (\d+)/.exec(body)?.[1])));
        s.on('error', reject);
      });
      expect(ok).toBe(200);
    } finally {
      await hub.dispose();
    }
  });
});
