import { networkInterfaces } from 'node:os';

/** Non-internal IPv4 addresses of this machine, sorted so the result is stable across calls. */
export function lanIPv4(): string[] {
  const out = new Set<string>();
  for (const list of Object.values(networkInterfaces())) {
    for (const a of list ?? []) {
      if (a.family === 'IPv4' && !a.internal) out.add(a.address);
    }
  }
  return [...out].sort();
}

/** Base URLs a browser can reach the hub at: every LAN address first, then localhost. */
export function hubUrls(scheme: 'https' | 'http', host: string, port: number): string[] {
  const loopbackOnly = host === '127.0.0.1' || host === 'localhost' || host === '::1';
  const hosts = host === '0.0.0.0' || host === '::' ? [...lanIPv4(), 'localhost'] : loopbackOnly ? ['localhost'] : [host];
  return hosts.map((h) => `${scheme}://${h}:${port}`);
}
