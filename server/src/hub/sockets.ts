// The WebSocket side of the hub apart from what a connection does: the upgrade handler (which path, which token),
// the three WebSocket servers (/ws, /rosbridge, /foxglove), the heartbeat, and the send helpers for /ws sessions.
import type { IncomingMessage } from 'node:http';
import type { Duplex } from 'node:stream';
import { WebSocketServer, type WebSocket } from 'ws';
import { errorMessage, type ErrorCode, type HubToCamera, type HubToConsumer } from '@roundel/protocol';
import { requestToken } from '../http-routes.ts';
import { tokenEquals } from '../tokens.ts';
import { errorText, type HubContext } from './context.ts';
import { flushPoses } from './publisher.ts';
import type { Session } from './session.ts';

/** Sockets that stop answering WebSocket pings (a phone that left the Wi-Fi) are closed after this to 2× this. */
const HEARTBEAT_MS = 15_000;

/** Any message the hub sends on /ws (its shape is the protocol's). */
export type HubMessage = HubToCamera | HubToConsumer;

export function sendJson(ctx: HubContext, s: Session, msg: HubMessage): void {
  // Keeps the order consumers saw before poses were coalesced: poses computed earlier go out first.
  if (ctx.outbox.pendingPoses.size > 0 && s.role !== 'camera') flushPoses(ctx);
  if (s.ws.readyState === s.ws.OPEN) s.ws.send(JSON.stringify(msg));
}

export function sendError(ctx: HubContext, s: Session, code: ErrorCode, message: string, ref?: string): void {
  ctx.stats.errorsSent[code] = (ctx.stats.errorsSent[code] ?? 0) + 1;
  sendJson(ctx, s, errorMessage(code, message.slice(0, 2000), ref?.slice(0, 128)));
}

/** Sends one error, then closes: for a socket that is not (or no longer) allowed in. */
export function refuse(ctx: HubContext, s: Session, code: ErrorCode, message: string): void {
  if (s.closing) return;
  s.closing = true;
  sendError(ctx, s, code, message);
  s.ws.close(1008, code);
  setTimeout(() => s.ws.terminate(), 1000).unref();
}

export function ack(ctx: HubContext, s: Session, ref: string, requestId?: string): void {
  sendJson(ctx, s, requestId === undefined ? { type: 'ack', ref } : { type: 'ack', ref, requestId });
}

/** The hub's WebSocket servers, and what hands an HTTP upgrade to one of them. */
export interface SocketServers {
  onUpgrade(req: IncomingMessage, socket: Duplex, head: Buffer): void;
  stopHeartbeat(): void;
  /** Closes the three servers (their sockets are closed by their owners first). */
  close(): void;
}

/** Makes the /ws, /rosbridge and /foxglove servers; `onConnection` runs for every /ws socket. */
export function createSocketServers(ctx: HubContext, onConnection: (ws: WebSocket) => void): SocketServers {
  const { o, log, stats } = ctx;
  // Frames up to 4× the limit are read and answered with tooLarge; beyond that ws closes the socket with 1009.
  const maxPayload = Math.max(o.maxMessageBytes * 4, 1024 * 1024);
  const wss = new WebSocketServer({ noServer: true, maxPayload, perMessageDeflate: false });
  const rosWss = new WebSocketServer({ noServer: true, maxPayload, perMessageDeflate: false });
  const foxWss = new WebSocketServer({
    noServer: true,
    maxPayload: 64 * 1024,
    perMessageDeflate: false,
    handleProtocols: ctx.foxglove.handleProtocols,
  });
  foxWss.on('connection', (ws: WebSocket, req: IncomingMessage) => {
    stats.connections++;
    ws.on('error', (err) => log.debug(`foxglove socket error: ${errorText(err)}`));
    ctx.foxglove.accept(ws, `${req.socket.remoteAddress ?? '?'}:${req.socket.remotePort ?? '?'}`);
  });
  wss.on('connection', onConnection);
  rosWss.on('connection', (ws: WebSocket) => {
    stats.connections++;
    ws.on('error', (err) => log.debug(`rosbridge socket error: ${errorText(err)}`));
    ctx.rosbridge.accept(ws);
  });

  const alive = new WeakMap<WebSocket, boolean>();
  const servers = [wss, rosWss, foxWss];
  const heartbeatTimer = setInterval(() => {
    for (const server of servers) {
      for (const ws of server.clients) {
        if (alive.get(ws) === false) {
          ws.terminate();
          continue;
        }
        alive.set(ws, false);
        ws.ping();
      }
    }
  }, HEARTBEAT_MS);
  heartbeatTimer.unref();
  for (const server of servers) {
    server.on('connection', (ws: WebSocket) => {
      alive.set(ws, true);
      ws.on('pong', () => alive.set(ws, true));
    });
  }

  function onUpgrade(req: IncomingMessage, socket: Duplex, head: Buffer): void {
    socket.on('error', () => socket.destroy());
    let url: URL;
    try {
      url = new URL(req.url ?? '/', 'http://hub.invalid');
    } catch {
      socket.end('HTTP/1.1 400 Bad Request\r\nConnection: close\r\n\r\n');
      return;
    }
    if (url.pathname === '/ws') {
      wss.handleUpgrade(req, socket, head, (ws) => wss.emit('connection', ws, req));
      return;
    }
    if (url.pathname === '/rosbridge' || url.pathname === '/foxglove') {
      const name = url.pathname.slice(1);
      const token = requestToken(req, url);
      if (!tokenEquals(token, ctx.readToken) && !tokenEquals(token, ctx.adminToken)) {
        const body = token
          ? `badToken: the ${name} endpoint needs ?token=<read token>\n`
          : `notAuthenticated: the ${name} endpoint needs ?token=<read token>\n`;
        socket.end(
          `HTTP/1.1 401 Unauthorized\r\nContent-Type: text/plain\r\nContent-Length: ${Buffer.byteLength(body)}\r\nConnection: close\r\n\r\n${body}`,
        );
        return;
      }
      const target = name === 'rosbridge' ? rosWss : foxWss;
      // sockets let in by the read token are closed when it is revoked
      const viaReadToken = !tokenEquals(token, ctx.adminToken);
      target.handleUpgrade(req, socket, head, (ws) => {
        if (viaReadToken) ctx.readTokenSockets.add(ws);
        ws.once('close', () => ctx.readTokenSockets.delete(ws));
        target.emit('connection', ws, req);
      });
      return;
    }
    socket.end('HTTP/1.1 404 Not Found\r\nConnection: close\r\n\r\n');
  }

  return {
    onUpgrade,
    stopHeartbeat: () => clearInterval(heartbeatTimer),
    close() {
      for (const server of servers) server.close();
    },
  };
}
