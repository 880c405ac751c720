// Shared by the dashboard suites: simulated phones that play a SimWorld to a real hub over WebSocket in real time, and
// admin / robot sockets.
import { playRealtime, type SimWorld, WsCamera } from '@roundel/server/sim';
import { sleep } from './browser-helpers.ts';

export { connectClient } from '@roundel/server/sim';

/** One simulated phone per camera of a world, playing it to the hub until the next world or stop(). */
export class SimFleet {
  private cams: WsCamera[] = [];
  private stopping = false;
  private running: Promise<void> = Promise.resolve();
  constructor(
    private readonly wsUrl: string,
    private readonly token: string,
    private readonly maxMs: number,
  ) {}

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
