// The laptop dashboard: admin-token gate, then the app (app.ts: live map, setup, registration, targets, cameras,
// hand-off timeline, recording and actionable warnings) over the one reconnecting socket of @roundel/client.
import { fromWebSocketCtor, HubSocket, type HubLink } from '@roundel/client';
import { PROTOCOL_VERSION } from '@roundel/protocol';
import { App } from './app.ts';
import { $ } from './dom.ts';
import { hooks } from './test-hooks.ts';
import './style.css';

const TOKEN_KEY = 'roundel.dashboard.adminToken';

/** Takes the admin token from ?token= (then removes it from the address bar) or from this tab's session storage. */
function takeToken(): string | null {
  const url = new URL(location.href);
  const t = url.searchParams.get('token');
  if (t) {
    sessionStorage.setItem(TOKEN_KEY, t);
    url.searchParams.delete('token');
    history.replaceState(null, '', url.pathname + url.search + url.hash);
  }
  return sessionStorage.getItem(TOKEN_KEY);
}

function showGate(message: string): void {
  document.getElementById('app')?.remove();
  $('gate-message').textContent = message;
  $('gate').hidden = false;
  hooks.gate = message;
  hooks.authenticated = false;
}

const token = takeToken();
if (!token) {
  showGate("This page needs the hub's admin token, and this tab has none.");
} else {
  let app: App | null = null;
  const conn: HubSocket<'hubToConsumer'> = new HubSocket({
    url: `${location.protocol === 'http:' ? 'ws' : 'wss'}://${location.host}/ws`,
    createSocket: fromWebSocketCtor(WebSocket),
    direction: 'hubToConsumer',
    hello: () => ({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token, name: 'dashboard' }),
    backoff: { initialMs: 500, maxMs: 8000, factor: 2, jitter: 0 },
    onLink(l: HubLink) {
      if (l.kind === 'refused') {
        sessionStorage.removeItem(TOKEN_KEY);
        app = null;
        const why =
          l.code === 'badToken' || l.code === 'notAuthenticated'
            ? "The hub did not accept this admin token (it may be from another hub, or the hub's tokens were reset)."
            : `The hub refused this dashboard: ${l.code} — ${l.message}`;
        showGate(why);
        return;
      }
      if (l.kind === 'open' && !app) {
        $('gate').hidden = true;
        app = new App(conn, token);
        hooks.gate = null;
      }
      if (!app)
        showGate(l.kind === 'connecting' ? 'Connecting to the hub…' : `Waiting for the hub (${l.kind === 'waiting' ? l.reason : ''})…`);
      app?.setLink(l);
    },
    onMessage(m) {
      app?.onMessage(m);
    },
    onInvalid(f) {
      console.warn(`roundel: ignored a message from the hub (${f.code}: ${f.message})`);
    },
  });
  conn.start();
}
