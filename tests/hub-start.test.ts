// The hub as `npm start` runs it: server/src/main.ts under tsx (Node's own ESM loader, not vitest's), so every module
// it loads — the CommonJS Foxglove and ROS packages included — must import there. It prints its endpoints and answers
// on /, /foxglove and /rosbridge.
import { spawn, type ChildProcess } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { request } from 'node:https';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import WebSocket from 'ws';
import { afterAll, describe, expect, it } from 'vitest';

const root = fileURLToPath(new URL('..', import.meta.url));
const dataDir = mkdtempSync(join(tmpdir(), 'roundel-start-'));
let child: ChildProcess | null = null;

afterAll(() => {
  if (child && child.exitCode === null && child.pid) process.kill(child.pid);
  rmSync(dataDir, { recursive: true, force: true });
});

function firstMessage(url: string, protocols: string[], send?: string): Promise<string> {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(url, protocols, { rejectUnauthorized: false });
    ws.on('open', () => send && ws.send(send));
    ws.on('message', (d) => {
      resolve(String(d));
      ws.close();
    });
    ws.on('error', reject);
  });
}

describe('npm start', () => {
  it('starts the hub, prints the Foxglove and rosbridge URLs, and both endpoints answer', async () => {
    child = spawn(
      join(root, 'node_modules', '.bin', 'tsx'),
      ['server/src/main.ts', '--host', '127.0.0.1', '--port', '0', '--data', dataDir, '--no-qr'],
      { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] },
    );
    let out = '';
    child.stdout!.on('data', (d) => (out += d));
    child.stderr!.on('data', (d) => (out += d));
    const started = await new Promise<string>((resolve, reject) => {
      const t = setTimeout(() => reject(new Error(`the hub did not start in 30 s:\n${out}`)), 30_000);
      child!.on('exit', (code) => {
        clearTimeout(t);
        reject(new Error(`the hub exited with ${code}:\n${out}`));
      });
      const poll = setInterval(() => {
        if (/Data directory:/.test(out)) {
          clearInterval(poll);
          clearTimeout(t);
          resolve(out);
        }
      }, 50);
    });
    const fox = /Foxglove: (wss:\/\/\S+)/.exec(started)?.[1];
    const ros = /Robots \/ ROS: (wss:\/\/\S+)/.exec(started)?.[1];
    expect(fox).toMatch(/\/foxglove\?token=/);
    expect(ros).toMatch(/\/rosbridge\?token=/);
    const serverInfo = JSON.parse(await firstMessage(fox!, ['foxglove.websocket.v1']));
    expect(serverInfo).toMatchObject({ op: 'serverInfo', name: 'Roundel hub', capabilities: ['time'] });
    const topics = JSON.parse(await firstMessage(ros!, [], JSON.stringify({ op: 'call_service', id: 't', service: '/rosapi/topics' })));
    expect(topics).toMatchObject({ op: 'service_response', id: 't', result: true, values: { topics: ['/roundel/poses'] } });
    const port = Number(new URL(fox!).port);
    const home = await new Promise<string>((resolve, reject) => {
      request({ host: '127.0.0.1', port, path: '/', rejectUnauthorized: false }, (res) => {
        let b = '';
        res.on('data', (c) => (b += c));
        res.on('end', () => resolve(b));
      })
        .on('error', reject)
        .end();
    });
    expect(home).toContain('Start in three steps');
  }, 60_000);
});
