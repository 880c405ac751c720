// Shared by the dashboard suites: simulated phones that play a SimWorld to a real hub over WebSocket in real time, and
// admin / robot sockets.
import WebSocket from 'ws';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import { playRealtime, type SimWorld, WsCamera } from '@roundel/server/sim';
import { sleep } from './browser-helpers.ts';

/** A socket that has said hello with `role` and `token` and been welcomed; every message (the welcome too) goes to onMessage. */
export function connectClient(wsUrl: string, token: string, role: 'dashboard' | 'robot', onMessage: (m: { type: string; [k: string]: unknown }) => void): Promise<WebSocket> {
  return new Promise((resolve, reject) => {
    const ws = new WebSocket(wsUrl, { rejectUnauthorized: false });
    ws.on('open', () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role, token })));
    ws.on('message', (d) => {
      const m = JSON.parse(String(d));
      if (m.type === 'welcome') resolve(ws);
      if (m.type === 'error') reject(new Error(`${m.code}: ${m.message}`));
      onMessage(m);
    });
    ws.on('error', reject);
  });
}

/** One simulated phone per camera of a world, playing it to the hub until the next world or stop(). */
export class SimFleet {
  private cams: WsCamera[] = [];
  private stopping = false;
  private running: Promise<void> = Promise.resolve();
  constructor(private readonly wsUrl: string, private readonly token: string, private readonly maxMs: number) {}

  /** Stops the phones of the previous world, connects the new world's phones and plays it from its start time. */
  async play(world: SimWorld): Promise<void> {
    await this.stop();
    this.cams = world.cameras.map((c) => new WsCamera(world, c, { url: this.wsUrl, token: this.token }));
    await Promise.all(this.cams.map((c) => c.connect()));
    await sleep(Math.max(0, world.startTimeMs - Date.now()));
    this.running = playRealtime(world, this.cams, this.maxMs, () => this.stopping).catch((e) => console.error(`sim stopped: ${e}`));
  }

  async stop(): Promise<void> {
    this.stopping = true;
    await this.running;
    for (const c of this.cams) c.close();
    this.cams = [];
    this.stopping = false;
  }
}
