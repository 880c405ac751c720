// The HTTP(S) server: the routes' view of the hub (server/src/http-routes.ts serves them), TLS, the timeouts for
// connections that never finish a request, and listening on the port.
import { createServer as createHttpServer, type IncomingMessage, type Server, type ServerResponse } from 'node:http';
import { createServer as createHttpsServer } from 'node:https';
import type { AddressInfo } from 'node:net';
import { join as joinPath } from 'node:path';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import type { TlsMaterial } from '../certs.ts';
import { closeUnfinishedConnections } from '../connection-timeouts.ts';
import { handleRequest, type RouteContext } from '../http-routes.ts';
import { hubUrls } from '../lan.ts';
import { tokenEquals } from '../tokens.ts';
import { errorText, type HubContext } from './context.ts';
import { cameraInfos, configMessage, joinUrlFor } from './snapshots.ts';

/** Base URLs for a `?host=` the user gave (with or without a port), else the hub's LAN addresses. */
function baseUrls(ctx: HubContext, host: string | null): string[] {
  const scheme = ctx.o.tls ? 'https' : 'http';
  return host
    ? [`${scheme}://${host.includes(':') && !host.startsWith('[') ? host : `${host}:${ctx.boundPort}`}`]
    : hubUrls(scheme, ctx.o.host, ctx.boundPort);
}

export function routeContext(ctx: HubContext, tls: TlsMaterial | null, caFingerprint: string | null): RouteContext {
  const { o, state } = ctx;
  return {
    staticDirs: o.staticDirs,
    caCert: tls?.caCert ?? null,
    caFingerprint,
    isAdmin: (t: string | null) => tokenEquals(t, ctx.adminToken),
    joinInfo: (slot: string, host: string | null) => {
      if (slot !== 'any' && !ctx.slots.has(slot)) return null;
      const urls = baseUrls(ctx, host).map((b) => joinUrlFor(ctx, slot, b));
      return { slot, url: urls[0], urls, token: ctx.joinTokens.get(slot) };
    },
    configSnapshot: () => ({
      ...configMessage(ctx),
      calibrations: state.calibrations,
      registrations: state.registrations,
      cameras: cameraInfos(ctx),
    }),
    calibrations: () => state.calibrations,
    sheetDefaults: () => ({
      outerDiameterM: state.settings.detector.outerDiameterM,
      innerDiameterM: state.settings.detector.innerDiameterM,
      idBits: state.settings.detector.idBits,
      idMinHamming: state.settings.detector.idMinHamming,
    }),
    health: () => ({ ok: true, protocolVersion: PROTOCOL_VERSION, uptimeS: Math.round((ctx.now() - ctx.startedMs) / 1000) }),
    recordings: { dir: joinPath(o.dataDir, 'recordings'), activePath: () => (ctx.recording.active ? (ctx.recording.path ?? null) : null) },
    trustUrls: (host: string | null) => baseUrls(ctx, host).map((b) => `${b.replace(/\/$/, '')}/trust`),
  };
}

/** The server (HTTPS with TLS material, else HTTP) serving the routes; upgrades go to `onUpgrade`. */
export function createServer(
  ctx: HubContext,
  routes: RouteContext,
  tls: TlsMaterial | null,
  onUpgrade: (req: IncomingMessage, socket: import('node:stream').Duplex, head: Buffer) => void,
): Server {
  const requestHandler = (req: IncomingMessage, res: ServerResponse) => {
    handleRequest(req, res, routes).catch((err) => {
      ctx.log.error(`HTTP ${req.method} ${req.url} failed: ${errorText(err)}`);
      if (!res.headersSent) res.writeHead(500, { 'Content-Type': 'text/plain' });
      res.end('internal error\n');
    });
  };
  const server: Server = tls
    ? createHttpsServer({ key: tls.key, cert: tls.cert, handshakeTimeout: ctx.o.helloTimeoutMs }, requestHandler)
    : createHttpServer(requestHandler);
  closeUnfinishedConnections(server, ctx.o.helloTimeoutMs, tls !== null);
  server.on('upgrade', onUpgrade);
  server.on('clientError', (_err, socket) => socket.destroy());
  return server;
}

/** Listens on the options' host and port; resolves with the bound port, rejects with a sentence naming the option. */
export function listen(server: Server, port: number, host: string): Promise<number> {
  return new Promise<number>((resolvePromise, reject) => {
    const onError = (err: NodeJS.ErrnoException) => {
      reject(
        new Error(
          err.code === 'EADDRINUSE'
            ? `port ${port} on ${host} is in use; choose another with --port (0–65535)`
            : `cannot listen on ${host}:${port}: ${err.message}`,
        ),
      );
    };
    server.once('error', onError);
    server.listen(port, host, () => {
      server.off('error', onError);
      resolvePromise((server.address() as AddressInfo).port);
    });
  });
}
