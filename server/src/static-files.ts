import { createReadStream, existsSync, readdirSync, realpathSync, statSync } from 'node:fs';
import type { ServerResponse } from 'node:http';
import { extname, join, resolve, sep } from 'node:path';

const TYPES: Record<string, string> = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.webmanifest': 'application/manifest+json',
  '.map': 'application/json; charset=utf-8',
  '.wasm': 'application/wasm',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.jpg': 'image/jpeg',
  '.jpeg': 'image/jpeg',
  '.gif': 'image/gif',
  '.ico': 'image/x-icon',
  '.webp': 'image/webp',
  '.pdf': 'application/pdf',
  '.txt': 'text/plain; charset=utf-8',
  '.csv': 'text/csv; charset=utf-8',
  '.y4m': 'video/x-yuv4mpeg',
  '.woff2': 'font/woff2',
  '.crt': 'application/x-x509-ca-cert',
};

export function contentType(path: string): string {
  return TYPES[extname(path).toLowerCase()] ?? 'application/octet-stream';
}

/**
 * Maps a URL path below a mount point to a file inside `root`, or null when it would leave `root`
 * (`..`, encoded slashes or backslashes, NUL, symlinks pointing outside) or does not decode.
 */
export function resolveInside(root: string, urlPath: string): string | null {
  let decoded: string;
  try {
    decoded = decodeURIComponent(urlPath);
  } catch {
    return null;
  }
  if (decoded.includes('\0') || decoded.includes('\\')) return null;
  const parts = decoded.split('/').filter((p) => p !== '' && p !== '.');
  if (parts.some((p) => p === '..')) return null;
  const absRoot = resolve(root);
  const full = resolve(absRoot, ...parts);
  if (full !== absRoot && !full.startsWith(absRoot + sep)) return null;
  if (existsSync(full)) {
    try {
      const real = realpathSync(full);
      const realRoot = realpathSync(absRoot);
      if (real !== realRoot && !real.startsWith(realRoot + sep)) return null;
    } catch {
      return null;
    }
  }
  return full;
}

/**
 * Sends the file for `urlPath` from `root`: directories get their index.html, and with `spaFallback` a path
 * without an extension that matches nothing gets root/index.html (client-side routes). Returns false when
 * nothing was found, so the caller can answer 404.
 */
export function sendStatic(res: ServerResponse, root: string, urlPath: string, method: string, spaFallback = false): boolean | 'forbidden' {
  const file = resolveInside(root, urlPath);
  if (file === null) return 'forbidden';
  let target: string | null = null;
  try {
    const st = statSync(file);
    if (st.isFile()) target = file;
    else if (st.isDirectory() && existsSync(join(file, 'index.html'))) target = join(file, 'index.html');
  } catch {
    // not found: maybe a client-side route
  }
  if (!target && spaFallback && extname(file) === '' && existsSync(join(root, 'index.html'))) target = join(root, 'index.html');
  if (!target) return false;
  const st = statSync(target);
  const immutable = /[.-][0-9a-zA-Z_-]{8,}\.(js|css|wasm|png|svg|woff2)$/.test(target) && target.includes(`${sep}assets${sep}`);
  res.writeHead(200, {
    'Content-Type': contentType(target),
    'Content-Length': st.size,
    'Cache-Control': immutable ? 'public, max-age=31536000, immutable' : 'no-cache',
  });
  if (method === 'HEAD') {
    res.end();
    return true;
  }
  createReadStream(target)
    .on('error', () => res.destroy())
    .pipe(res);
  return true;
}

/** Top-level entries of a folder (for the index and placeholder pages); [] when it does not exist. */
export function listDir(dir: string): string[] {
  try {
    return readdirSync(dir, { withFileTypes: true })
      .filter((d) => !d.name.startsWith('.'))
      .map((d) => d.name + (d.isDirectory() ? '/' : ''))
      .sort();
  } catch {
    return [];
  }
}
