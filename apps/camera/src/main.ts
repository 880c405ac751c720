// The phone page: join the hub (a join link, or the form), then track (tracking.ts) with the screen and the menu.
import './style.css';
import { parseJoinInput, joinTarget } from './join.ts';
import { wireMenu } from './menu.ts';
import { keepScreenOn } from './power.ts';
import { startScreen } from './screen.ts';
import * as store from './storage.ts';
import { hooks, reportError } from './test-hooks.ts';
import { Tracker } from './tracking.ts';
import { $, notice } from './ui.ts';

const join = parseJoinInput(location.href, location) ?? store.lastJoin();
if (!join) showJoinForm();
else {
  store.saveJoin(join);
  void startTracking(join);
}

function showJoinForm(): void {
  $('join').hidden = false;
  $('join-form').addEventListener('submit', (ev) => {
    ev.preventDefault();
    const url = ($('join-url') as HTMLInputElement).value.trim();
    const token = ($('join-token') as HTMLInputElement).value.trim();
    const target = joinTarget(url, token);
    if (!target) {
      const err = $('join-error');
      err.hidden = false;
      err.textContent = 'That is neither a join link (…/camera/?slot=…&token=…) nor a hub address with a token.';
      return;
    }
    location.href = target;
  });
}

async function startTracking(j: store.JoinInfo): Promise<void> {
  $('track').hidden = false;
  const t = new Tracker(j, $<HTMLVideoElement>('preview'), deviceName());
  await t.camera.restart();
  wireMenu(t);
  let releaseWakeLock = keepScreenOn((held) => (hooks.wakeLock = held));
  window.addEventListener('pagehide', () => {
    releaseWakeLock();
    releaseWakeLock = () => {};
  });
  startScreen(t);
}

function deviceName(): string {
  const ua = navigator.userAgent;
  const m = /\(([^;)]+);?[^)]*\)/.exec(ua);
  return (m?.[1] ?? 'browser').slice(0, 60);
}

// ---------------------------------------------------------------- offline install (only where the hub's certificate is trusted)

// MODE, not PROD: PROD follows NODE_ENV, which test runners set to 'test' around `vite build`
if ('serviceWorker' in navigator && import.meta.env.MODE === 'production') {
  navigator.serviceWorker.register(`${import.meta.env.BASE_URL}sw.js`, { scope: import.meta.env.BASE_URL }).catch((err: unknown) => {
    // Chromium refuses service workers on a certificate the phone does not trust; everything else still works online
    reportError(`service worker not registered: ${String(err)}`);
    const el = $('menu-info');
    if (el) el.dataset.trust = 'untrusted';
    if (join)
      notice(
        'Works online. To install this app and use it offline, trust the hub’s certificate: open Settings ⚙ → “Trust this hub”.',
        8000,
      );
  });
}
