// Reads a join URL (https://HOST:PORT/camera/?slot=r0c1&token=…[&hub=HOST:PORT]) into what the hub connection needs.
import type { JoinInfo } from './storage.ts';

const SLOT = /^r\d{1,2}c\d{1,2}$/;
const HOST = /^[A-Za-z0-9.:[\]-]{1,255}$/;

/**
 * The join described by `href`, or null when it has no token. The WebSocket goes to the page's own host (ws:// only
 * when the page itself is plain http, e.g. the Vite dev server's proxy) unless `hub=HOST:PORT` names another hub (wss://).
 */
export function parseJoinInput(href: string, page: { protocol: string; host: string }): JoinInfo | null {
  let u: URL;
  try {
    u = new URL(href);
  } catch {
    return null;
  }
  const token = u.searchParams.get('token');
  if (!token) return null;
  const slot = u.searchParams.get('slot') ?? undefined;
  const hubParam = u.searchParams.get('hub');
  const host = hubParam && HOST.test(hubParam) ? hubParam : page.host;
  const secure = page.protocol === 'https:' || host !== page.host;
  const info: JoinInfo = { token, wsUrl: `${secure ? 'wss' : 'ws'}://${host}/ws`, hubLabel: host };
  if (slot && SLOT.test(slot)) info.slot = slot;
  return info;
}

/** The page URL to open for a pasted join link, or a hub address plus a token; null when it is neither. */
export function joinTarget(input: string, token: string): string | null {
  let text = input;
  if (!/^https?:\/\//i.test(text)) text = `https://${text}`;
  let u: URL;
  try {
    u = new URL(text);
  } catch {
    return null;
  }
  if (u.searchParams.get('token')) return u.href;
  if (!token) return null;
  return `https://${u.host}/camera/?token=${encodeURIComponent(token)}`;
}
