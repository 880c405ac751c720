// Small screen helpers of the phone page: elements by id, the notice line, the connection pill.
import type { HubLink } from '@roundel/client';

export const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

let noticeTimer: ReturnType<typeof setTimeout> | null = null;

/** Shows `text` in the notice line (hidden again after hideAfterMs when > 0). */
export function notice(text: string, hideAfterMs = 0): void {
  const el = $('notice');
  el.hidden = false;
  el.textContent = text;
  if (noticeTimer) clearTimeout(noticeTimer);
  if (hideAfterMs > 0) noticeTimer = setTimeout(hideNotice, hideAfterMs);
}

export function hideNotice(): void {
  $('notice').hidden = true;
}

export function renderConnection(s: HubLink): void {
  const el = $('conn');
  el.className = `pill ${s.kind}`;
  if (s.kind === 'open') el.textContent = 'connected';
  else if (s.kind === 'connecting') el.textContent = s.attempt ? `reconnecting (try ${s.attempt + 1})` : 'connecting…';
  else if (s.kind === 'waiting')
    el.textContent = `hub unreachable · retry in ${Math.max(0, Math.round((s.retryAtMs - Date.now()) / 1000))} s`;
  else if (s.kind === 'refused') el.textContent = `refused: ${s.code}`;
  else el.textContent = 'closed';
  if (s.kind === 'refused') notice(`The hub refused this camera (${s.code}): ${s.message}`);
}
