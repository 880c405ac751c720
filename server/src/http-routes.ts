import type { IncomingMessage, ServerResponse } from 'node:http';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import QRCode from 'qrcode';
import { SlotId } from '@roundel/protocol';
import { indexPage, placeholderPage, trustPage } from './pages.ts';
import { listDir, sendStatic } from './static-files.ts';
import { listRecordings, sendRecording } from './recordings.ts';
import { sheetResponse } from './sheets-route.ts';
import { calibrationFileResponse } from './calibration-route.ts';
import { homePage } from './home-page.ts';

/** What the HTTP routes need from the hub. */
export interface RouteContext {
  staticDirs: { camera: string; dashboard: string; public: string };
  caCert: string | null;
  caFingerprint: string | null;
  isAdmin(token: string | null): boolean;
  /** Join link for a slot ('any' = next free slot) on the given base URL; null when the slot is not in the grid. */
  joinInfo(slot: string, baseUrl: string | null): { slot: string; url: string; urls: string[]; token: string } | null;
  /** Grid, slots, world frame, settings and calibrations (admin only). */
  configSnapshot(): unknown;
  health(): unknown;
  /** Where recordings are written, and the file being written now (null when not recording). */
  recordings?: { dir: string; activePath(): string | null };
  /** The /trust page's URLs on the given base URL (LAN addresses first), for its QR code. */
  trustUrls?(host: string | null): string[];
  /** Stored calibrations by device id, then "WxH" (for /api/calibrations/<deviceId>). */
  calibrations?(): Record<string, Record<string, import('@roundel/protocol').Calibration>>;
  /** The marker diameters and ID code the hub is set to (the sheets' defaults and the home page's links). */
  sheetDefaults?(): import('./sheets-route.ts').SheetDefaults;
}

const SECURITY_HEADERS = {
  'X-Content-Type-Options': 'nosniff',
  'Referrer-Policy': 'no-referrer',
  'X-Frame-Options': 'DENY',
};

function send(res: ServerResponse, status: number, type: string, body: string | Uint8Array, extra: Record<string, string> = {}): void {
  res.writeHead(status, { 'Content-Type': type, 'Content-Length': Buffer.byteLength(body), 'Cache-Control': 'no-store', ...extra });
  res.end(body);
}

function json(res: ServerResponse, status: number, value: unknown): void {
  send(res, status, 'application/json; charset=utf-8', JSON.stringify(value));
}

/** Token from `?token=` or `Authorization: Bearer …`. */
export function requestToken(req: IncomingMessage, url: URL): string | null {
  const q = url.searchParams.get('token');
  if (q) return q;
  const h = req.headers.authorization;
  if (h && /^Bearer /i.test(h)) return h.slice(7).trim();
  return null;
}

export async function handleRequest(req: IncomingMessage, res: ServerResponse, ctx: RouteContext): Promise<void> {
  for (const [k, v] of Object.entries(SECURITY_HEADERS)) res.setHeader(k, v);
  const method = req.method ?? 'GET';
  let url: URL;
  try {
    url = new URL(req.url ?? '/', 'http://hub.invalid');
  } catch {
    return send(res, 400, 'text/plain; charset=utf-8', 'bad request URL\n');
  }
  if (method !== 'GET' && method !== 'HEAD') {
    return send(res, 405, 'text/plain; charset=utf-8', `${method} is not supported; the hub serves GET and HEAD only\n`, {
      Allow: 'GET, HEAD',
    });
  }
  const path = url.pathname;

  if (path === '/healthz') return json(res, 200, ctx.health());
  if (path === '/ca.crt') {
    if (!ctx.caCert)
      return send(res, 404, 'text/plain; charset=utf-8', 'this hub uses a user-supplied certificate (--cert); there is no local CA\n');
    return send(res, 200, 'application/x-x509-ca-cert', ctx.caCert, { 'Content-Disposition': 'attachment; filename="roundel-ca.crt"' });
  }
  if (path === '/trust' || path === '/trust/') return send(res, 200, 'text/html; charset=utf-8', trustPage(ctx.caFingerprint));
  // Printable sheets made on demand (other /sheets/ paths fall through to public/).
  const sheet = path.startsWith('/sheets/') ? sheetResponse(path, url.searchParams, ctx.sheetDefaults?.()) : null;
  if (sheet)
    return send(
      res,
      sheet.status,
      sheet.type,
      sheet.body,
      sheet.filename ? { 'Content-Disposition': `attachment; filename="${sheet.filename}"` } : {},
    );

  if (path.startsWith('/api/')) {
    const token = requestToken(req, url);
    if (!ctx.isAdmin(token)) {
      return json(res, 401, {
        error: token ? 'badToken' : 'notAuthenticated',
        message: 'this route needs the admin token (?token=… or Authorization: Bearer …)',
      });
    }
    const join = /^\/api\/join\/([^/]+)$/.exec(path);
    if (join) {
      const slot = decodeURIComponent(join[1]);
      if (slot !== 'any' && !SlotId.safeParse(slot).success)
        return json(res, 400, { error: 'unknownSlot', message: `"${slot}" is not a slot id like r0c1 or "any"` });
      const host = url.searchParams.get('host');
      if (host !== null && !/^[A-Za-z0-9.:[\]-]{1,255}$/.test(host))
        return json(res, 400, { error: 'badMessage', message: 'host must be a host name or address, optionally with :port' });
      const info = ctx.joinInfo(slot, host);
      if (!info) return json(res, 404, { error: 'unknownSlot', message: `slot ${slot} is not in the current grid` });
      const format = url.searchParams.get('format') ?? 'json';
      if (format === 'svg') return send(res, 200, 'image/svg+xml', await QRCode.toString(info.url, { type: 'svg', margin: 2 }));
      if (format === 'png') return send(res, 200, 'image/png', await QRCode.toBuffer(info.url, { type: 'png', margin: 2, scale: 8 }));
      if (format !== 'json')
        return json(res, 400, { error: 'badMessage', message: `format must be json, svg or png, got ${JSON.stringify(format)}` });
      const svg = await QRCode.toString(info.url, { type: 'svg', margin: 2 });
      return json(res, 200, { ...info, svg });
    }
    if (path === '/api/config') return json(res, 200, ctx.configSnapshot());
    if (ctx.recordings && (path === '/api/recordings' || path === '/api/recordings/')) {
      return json(res, 200, { recordings: listRecordings(ctx.recordings.dir, ctx.recordings.activePath()) });
    }
    const rec = /^\/api\/recordings\/([^/]+)$/.exec(path);
    if (ctx.recordings && rec) {
      const r = sendRecording(res, ctx.recordings.dir, rec[1], method, ctx.recordings.activePath());
      if (r.status !== 200) return json(res, r.status, { error: r.status === 404 ? 'notFound' : 'badMessage', message: r.message });
      return;
    }
    const cal = /^\/api\/calibrations\/([^/]+)$/.exec(path);
    if (cal && ctx.calibrations) {
      const r = calibrationFileResponse(cal[1], url.searchParams, ctx.calibrations());
      return send(res, r.status, r.type, r.body, r.filename ? { 'Content-Disposition': `attachment; filename="${r.filename}"` } : {});
    }
    if (path === '/api/trust' && ctx.trustUrls) {
      const host = url.searchParams.get('host');
      if (host !== null && !/^[A-Za-z0-9.:[\]-]{1,255}$/.test(host))
        return json(res, 400, { error: 'badMessage', message: 'host must be a host name or address, optionally with :port' });
      const urls = ctx.trustUrls(host);
      const format = url.searchParams.get('format') ?? 'json';
      if (format === 'svg') return send(res, 200, 'image/svg+xml', await QRCode.toString(urls[0], { type: 'svg', margin: 2 }));
      if (format !== 'json')
        return json(res, 400, { error: 'badMessage', message: `format must be json or svg, got ${JSON.stringify(format)}` });
      return json(res, 200, { url: urls[0], urls, svg: await QRCode.toString(urls[0], { type: 'svg', margin: 2 }) });
    }
    return json(res, 404, {
      error: 'unknownType',
      message: `no API route ${path}; routes: /api/join/<slot|any>, /api/config, /api/recordings[/<file>], /api/calibrations/<deviceId>, /api/trust`,
    });
  }

  for (const app of ['camera', 'dashboard'] as const) {
    if (path === `/${app}`) {
      res.writeHead(301, { Location: `/${app}/${url.search}` });
      return void res.end();
    }
    if (path.startsWith(`/${app}/`)) {
      const dir = ctx.staticDirs[app];
      if (!existsSync(join(dir, 'index.html'))) {
        return send(res, 200, 'text/html; charset=utf-8', placeholderPage(app, dir, listDir(join(dir, '..'))));
      }
      const r = sendStatic(res, dir, path.slice(app.length + 1), method, true);
      if (r === 'forbidden') return send(res, 403, 'text/plain; charset=utf-8', 'forbidden path\n');
      if (!r) return send(res, 404, 'text/plain; charset=utf-8', `not found: ${path}\n`);
      return;
    }
  }

  if (path === '/' || path === '/index.html') {
    if (existsSync(join(ctx.staticDirs.public, 'index.html'))) {
      sendStatic(res, ctx.staticDirs.public, '/index.html', method);
      return;
    }
    const built = {
      publicFiles: listDir(ctx.staticDirs.public),
      cameraBuilt: existsSync(join(ctx.staticDirs.camera, 'index.html')),
      dashboardBuilt: existsSync(join(ctx.staticDirs.dashboard, 'index.html')),
    };
    return send(
      res,
      200,
      'text/html; charset=utf-8',
      ctx.sheetDefaults ? homePage({ ...built, sheets: ctx.sheetDefaults() }) : indexPage(built),
    );
  }
  const r = sendStatic(res, ctx.staticDirs.public, path, method);
  if (r === 'forbidden') return send(res, 403, 'text/plain; charset=utf-8', 'forbidden path\n');
  if (!r) return send(res, 404, 'text/plain; charset=utf-8', `not found: ${path}\n`);
}
