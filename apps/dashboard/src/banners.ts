// Actionable warnings above the map: refused phones, lost calibrations, clocks in trouble, lagging frames, offline and
// uncalibrated cameras, targets not seen for a while; each with what to do.
import type { App } from './app.ts';
import { clockTrouble, LAG_WARN_MS } from './cameras-panel.ts';
import { $, esc } from './dom.ts';
import { hooks } from './test-hooks.ts';

export interface Banner {
  key: string;
  level: 'error' | 'warn';
  text: string;
  action: string;
}

export function banners(app: App): Banner[] {
  const out: Banner[] = [];
  const now = app.hubNow();
  const uncalibrated: string[] = [];
  for (const r of app.rejected) {
    if (now - r.timeMs > 120_000) continue;
    const who = `${r.name ? `${r.name} (${r.deviceId})` : r.deviceId}`;
    if (r.code === 'slotTaken') {
      out.push({
        key: `rejected-${r.deviceId}-${r.slot ?? ''}`,
        level: 'error',
        text: `Two phones for slot ${r.slot}: the hub refused ${who} because ${r.heldBy ?? 'another phone'} holds it.`,
        action: `Scan the QR code of an empty slot with ${who} (or drag ${r.heldBy ?? 'the holder'} to another slot first); if ${r.heldBy ?? 'the holder'} was replaced, close its page.`,
      });
    } else {
      out.push({
        key: `rejected-${r.deviceId}-${r.slot ?? ''}`,
        level: 'error',
        text: `The hub refused camera ${who}${r.slot ? ` for slot ${r.slot}` : ''}: ${r.code} — ${r.message}.`,
        action:
          r.code === 'noFreeSlot'
            ? "Every slot has a phone: add rows or columns to the grid, then scan the new slot's QR code."
            : 'Scan a current QR code from Setup.',
      });
    }
  }
  for (const c of app.cameras) {
    const name = c.slot ? `${c.slot}${c.name ? ` (${c.name})` : ''}` : c.deviceId;
    if (c.connected && (c.calibrationLost || (c.calibration === null && app.everCalibrated.has(c.deviceId)))) {
      out.push({
        key: `calibration-lost-${c.deviceId}`,
        level: 'error',
        text: `Camera ${name} lost its calibration${c.resolution ? ` (it now streams ${c.resolution.width}×${c.resolution.height}, which has none)` : ''}: its positions use a default lens.`,
        action:
          'Set the phone back to the resolution it was calibrated at (menu → Settings), or calibrate it again at this one (menu → Calibrate).',
      });
    }
    const trouble = c.connected ? clockTrouble(c, app.firstOffsetMs.get(c.deviceId)) : null;
    if (trouble) {
      out.push({
        key: `clock-${c.deviceId}`,
        level: 'warn',
        text: `Camera ${name}'s clock ${trouble}: latencies and fusion of its detections are off.`,
        action:
          'Keep the phone on the same Wi-Fi close to the access point, turn off battery saver and automatic time changes, or reload its page to resync.',
      });
    }
    if (c.connected && c.lag && c.lag.ms > LAG_WARN_MS) {
      out.push({
        key: `lag-${c.deviceId}`,
        level: 'warn',
        text: `Camera ${name}'s frames show the world ${c.lag.ms.toFixed(0)} ms later than its neighbours' do. The hub corrects this once the camera is registered (registration from the robots' passes solves it), but a lag that changes (a busy phone) cannot be corrected: the robot's position under it is then off by its speed × the change.`,
        action:
          'Close other apps on the phone, turn off battery saver, lower its resolution or frame rate (menu → Settings), or reload its page.',
      });
    }
    if (c.connected && (c.calibrationLost || (c.calibration === null && app.everCalibrated.has(c.deviceId)))) continue;
    if (!c.connected && c.slot) {
      out.push({
        key: `offline-${c.deviceId}`,
        level: 'error',
        text: `Camera ${name} is offline${c.lastSeenMs ? ` since ${new Date(c.lastSeenMs).toLocaleTimeString()}` : ''}.`,
        action:
          "Check the phone: the Roundel page open, screen on, same Wi-Fi as the hub. If it still does not reconnect, scan its slot's QR code again.",
      });
    } else if (c.connected && (c.state === 'uncalibrated' || c.calibration === null)) uncalibrated.push(c.slot ?? c.deviceId);
  }
  if (uncalibrated.length) {
    out.push({
      key: `uncalibrated-${uncalibrated.join('-')}`,
      level: 'warn',
      text: `${uncalibrated.length === 1 ? 'Camera' : `${uncalibrated.length} cameras`} ${uncalibrated.join(', ')} ${uncalibrated.length === 1 ? 'has' : 'have'} no calibration at its resolution: map outlines use a default lens.`,
      action: 'On each phone open the menu → Calibrate and film the printed calibration sheet from several angles.',
    });
  }
  const lostAfter = app.config?.settings.handoff.lostTimeoutMs ?? 1000;
  for (const t of app.map.tracks.values()) {
    const age = now - t.lastMs;
    if (age > Math.max(lostAfter, 1000)) {
      const p = t.pose.position;
      out.push({
        key: `lost-${t.id}`,
        level: 'warn',
        text: `Target ${t.id} not seen for ${(age / 1000).toFixed(0)} s (last at x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m).`,
        action:
          "Is the marker covered, flipped or outside every camera's view? Move it under a camera; the hub resumes the neighbouring cameras to find it.",
      });
    }
  }
  return out;
}

export function renderBanners(app: App): void {
  const list = banners(app);
  const html = list
    .map((b) => `<div class="banner ${b.level}" data-key="${esc(b.key)}"><b>${esc(b.text)}</b> ${esc(b.action)}</div>`)
    .join('');
  const el = $('banners');
  if (el.dataset.html !== html) {
    el.innerHTML = html;
    el.dataset.html = html;
  }
  hooks.banners = list;
}
