import type { MinimalSocket } from './socket.ts';

/** In-memory socket: the test plays the hub through open(), deliver(), hubClose() and reads what the client sent. */
export class FakeSocket implements MinimalSocket {
  readyState = 0;
  readonly sent: string[] = [];
  closedWith: { code?: number; reason?: string } | null = null;
  onopen: MinimalSocket['onopen'] = null;
  onclose: MinimalSocket['onclose'] = null;
  onerror: MinimalSocket['onerror'] = null;
  onmessage: MinimalSocket['onmessage'] = null;

  constructor(readonly url: string) {}

  send(data: string): void {
    if (this.readyState !== 1) throw new Error('FakeSocket: send while not open');
    this.sent.push(data);
  }

  close(code?: number, reason?: string): void {
    this.closedWith = { code, reason };
    this.readyState = 3;
  }

  /** Messages the client sent, parsed. */
  get messages(): { type: string; [k: string]: unknown }[] {
    return this.sent.map((s) => JSON.parse(s));
  }

  open(): void {
    this.readyState = 1;
    this.onopen?.();
  }

  deliver(data: unknown): void {
    this.onmessage?.({
      data: typeof data === 'string' || data instanceof Uint8Array || data instanceof ArrayBuffer ? data : JSON.stringify(data),
    });
  }

  hubClose(code = 1006, reason = ''): void {
    this.readyState = 3;
    this.onclose?.({ code, reason });
  }
}

export function fakeSocketFactory(): { sockets: FakeSocket[]; createSocket: (url: string) => FakeSocket } {
  const sockets: FakeSocket[] = [];
  return {
    sockets,
    createSocket: (url: string) => {
      const s = new FakeSocket(url);
      sockets.push(s);
      return s;
    },
  };
}
