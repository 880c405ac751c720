import type { IncomingMessage, Server } from 'node:http';
import type { Socket } from 'node:net';

/**
 * Closes every connection that has not sent a complete HTTP request (or WebSocket upgrade) within `timeoutMs` of
 * connecting, or of finishing TLS. The TLS handshake itself is bounded by the server's `handshakeTimeout`, which
 * the hub sets to the same value. Without this a socket that never speaks holds a file descriptor for minutes.
 */
export function closeUnfinishedConnections(server: Server, timeoutMs: number, tls: boolean): void {
  const timers = new WeakMap<Socket, NodeJS.Timeout>();
  const watch = (socket: Socket) => {
    const t = setTimeout(() => socket.destroy(), timeoutMs);
    t.unref();
    timers.set(socket, t);
    socket.once('close', () => clearTimeout(t));
  };
  const spoke = (req: IncomingMessage) => {
    const t = timers.get(req.socket);
    if (t) clearTimeout(t);
    timers.delete(req.socket);
  };
  server.on(tls ? 'secureConnection' : 'connection', watch);
  server.on('request', spoke);
  server.on('upgrade', spoke);
}
