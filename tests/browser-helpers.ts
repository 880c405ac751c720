// Shared by the real-Chromium suites: launch flags for Debian's Chromium as root, polling helpers, and a JSON GET on the hub.
import https from 'node:https';

/** Chromium flags that work as root on a closed network (see STACK-NOTES.md). */
export const CHROMIUM_ARGS = [
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

export const sleep = (ms: number) => new Promise((r) => setTimeout(r, ms));

/** What a value is known to be once it passed `if (v)`. */
export type Truthy<T> = Exclude<T, null | undefined | false | 0 | ''>;

/** Polls `f` every `pollMs` until it returns something truthy; throws naming `what` after `timeoutMs`. */
export async function until<T>(what: string, f: () => T | Promise<T>, timeoutMs = 15_000, pollMs = 100): Promise<Truthy<T>> {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const v = await f();
    if (v) return v as Truthy<T>;
    if (Date.now() > end) throw new Error(`timed out waiting for ${what}`);
    await sleep(pollMs);
  }
}

/** GET a JSON document from the hub over HTTPS (trusting its CA when given, else any certificate). */
export function getJson<T = unknown>(url: string, ca: string | null): Promise<T> {
  return new Promise((resolve, reject) => {
    https
      .get(url, ca ? { ca } : { rejectUnauthorized: false }, (res) => {
        let body = '';
        res.on('data', (c) => (body += c));
        res.on('end', () => {
          try {
            resolve(JSON.parse(body) as T);
          } catch (e) {
            reject(e);
          }
        });
      })
      .on('error', reject);
  });
}
