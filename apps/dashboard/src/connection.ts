// Dashboard socket: hello (role dashboard, admin token) → welcome, typed messages, reconnect after drops and hub restarts.
import { parseMessage, PROTOCOL_VERSION, type ConsumerToHub, type HubToConsumer } from '@roundel/protocol';

export type Link =
  | { kind: 'connecting' }
  | { kind: 'open'; sessionId: string }
  | { kind: 'waiting'; retryAtMs: number; reason: string }
  /** The hub refused the token (or version): a retry cannot succeed. */
  | { kind: 'refused'; code: string; message: string };

const FATAL = new Set(['badToken', 'notAuthenticated', 'clientTooOld', 'serverTooOld', 'forbidden']);

export class DashboardConnection {
  private ws: WebSocket | null = null;
  private attempt = 0;
  private refused = false;
  link: Link = { kind: 'connecting' };

  constructor(private o: { url: string; token: string; onLink(l: Link): void; onMessage(m: HubToConsumer): void }) {}

  start(): void { this.open(); }

  send(m: ConsumerToHub): boolean {
    if (this.ws?.readyState !== WebSocket.OPEN || this.link.kind !== 'open') return false;
    this.ws.send(JSON.stringify(m));
    return true;
  }

  private set(l: Link): void {
    this.link = l;
    this.o.onLink(l);
  }

  private open(): void {
    this.set({ kind: 'connecting' });
    const ws = new WebSocket(this.o.url);
    this.ws = ws;
    ws.onopen = () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token: this.o.token, name: 'dashboard' }));
    ws.onmessage = (ev) => {
      if (typeof ev.data !== 'string') return;
      const r = parseMessage('hubToConsumer', ev.data);
      if (!r.ok) { console.warn(`roundel: ignored a message from the hub (${r.code}: ${r.message})`); return; }
      const m = r.message;
      if (m.type === 'welcome') { this.attempt = 0; this.set({ kind: 'open', sessionId: m.sessionId }); }
      if (m.type === 'error' && FATAL.has(m.code) && this.link.kind !== 'open') {
        this.refused = true;
        this.set({ kind: 'refused', code: m.code, message: m.message });
      }
      this.o.onMessage(m);
    };
    ws.onclose = (ev) => {
      if (this.ws !== ws || this.refused) return;
      this.attempt++;
      const delay = Math.min(8000, 500 * 2 ** Math.min(this.attempt - 1, 4));
      this.set({ kind: 'waiting', retryAtMs: Date.now() + delay, reason: ev.reason || `closed (${ev.code})` });
      setTimeout(() => this.open(), delay);
    };
  }
}
