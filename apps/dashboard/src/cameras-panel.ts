// The cameras panel: one row per phone (slot, state, resolution, rate, battery, latency, clock and lag, calibration
// with its export links, device report, last seen), and what counts as a clock in trouble.
import type { CameraInfo } from '@roundel/protocol';
import type { App } from './app.ts';
import { $, esc } from './dom.ts';
import { STATE_COLOURS } from './palette.ts';
import { lagNote } from './lag-note.ts';

/** Round trip above this (ms) makes the offset uncertain by half of it. */
const CLOCK_RTT_WARN_MS = 100;
/** Offset drift above this (ms per minute), or a change of more than CLOCK_STEP_WARN_MS since first seen. */
const CLOCK_DRIFT_WARN_MS_PER_MIN = 2;
const CLOCK_STEP_WARN_MS = 50;

/** A camera whose frames show the world this much later than its neighbours' gets a warning, ms. */
export const LAG_WARN_MS = 60;

/** What is wrong with a camera's clock, in words, or null. */
export function clockTrouble(c: CameraInfo, firstOffsetMs?: number): string | null {
  const k = c.clock;
  if (!k || k.samples === 0) return null;
  if (k.driftMsPerMin !== null && Math.abs(k.driftMsPerMin) > CLOCK_DRIFT_WARN_MS_PER_MIN)
    return `drifts by ${k.driftMsPerMin.toFixed(1)} ms per minute against the hub's`;
  if (firstOffsetMs !== undefined && Math.abs(k.offsetMs - firstOffsetMs) > CLOCK_STEP_WARN_MS)
    return `jumped by ${(k.offsetMs - firstOffsetMs).toFixed(0)} ms since it joined`;
  if (k.rttMs !== null && k.rttMs > CLOCK_RTT_WARN_MS) return `cannot be synchronised well (ping round trip ${k.rttMs.toFixed(0)} ms)`;
  return null;
}

export function renderCameras(app: App): void {
  const now = app.hubNow();
  const ago = (t: number | null) => (t === null ? '—' : `${Math.max(0, (now - t) / 1000).toFixed(1)} s ago`);
  const f = (x: number | undefined, d = 1) => (x === undefined ? '—' : x.toFixed(d));
  const cams = [...app.cameras].sort((a, b) => (a.slot ?? '~').localeCompare(b.slot ?? '~'));
  const rows = cams
    .map((c) => {
      const calFile = (format: string, label: string) =>
        `<a class="cal-export" data-format="${format}" href="/api/calibrations/${encodeURIComponent(c.deviceId)}?format=${format}&resolution=${c.calibration!.width}x${c.calibration!.height}&token=${encodeURIComponent(app.token)}">${label}</a>`;
      const cal = c.calibration
        ? `yes, RMS ${c.calibration.rms.toFixed(2)} px (${c.calibration.views} views)<br><small>export: ${calFile('json', 'JSON')} · ${calFile('opencv-yaml', 'OpenCV YAML')} · ${calFile('opencv-xml', 'XML')} · ${calFile('ros-yaml', 'ROS')}</small>`
        : '<span class="warn">none</span>';
      const bat = c.battery ? `${Math.round(c.battery.level * 100)} %${c.battery.charging ? ' ⚡' : ''}` : '—';
      const lat = c.connected && c.slot && app.latencyBySlot.has(c.slot) ? `${app.latencyBySlot.get(c.slot)!.toFixed(0)} ms` : '—';
      const clock = c.clock
        ? `<span class="clock${clockTrouble(c) ? ' warn' : ''}" title="hub − phone clock; round trip of the best ping; drift">${c.clock.offsetMs >= 0 ? '+' : ''}${c.clock.offsetMs.toFixed(0)} ms` +
          `${c.clock.rttMs !== null ? `, RTT ${c.clock.rttMs.toFixed(1)} ms` : ''}${c.clock.driftMsPerMin !== null ? `, ${c.clock.driftMsPerMin.toFixed(1)} ms/min` : ''}</span>`
        : '—';
      const lag = c.lag
        ? `<br><span class="lag${c.lag.ms > LAG_WARN_MS ? ' warn' : ''}" title="how late its frames show the world behind the least late camera it overlaps with (measured in the overlaps, or solved with its registration). The hub corrects it once the camera is registered: its capture times are moved back by this, and its poses carry the time its frames show">frames ${c.lag.ms.toFixed(0)} ± ${Math.max(1, c.lag.stdMs).toFixed(0)} ms late${lagNote(c.lag)}</span>`
        : '';
      const report = c.deviceReport?.results.length
        ? `<span class="device-report">${c.deviceReport.results.map((r) => `${r.width}×${r.height}: ${r.fps.toFixed(0)} fps (${r.msPerFrame.toFixed(1)} ms)`).join('<br>')}</span>`
        : '—';
      const calCell =
        c.calibrationLost || (c.calibration === null && app.everCalibrated.has(c.deviceId))
          ? '<span class="warn">lost (none at this resolution)</span>'
          : cal;
      return (
        `<tr data-device="${esc(c.deviceId)}"><td>${c.slot ?? '—'}</td><td>${esc(c.name ?? c.deviceId)}</td>` +
        `<td><span class="state" style="color:${STATE_COLOURS[c.state]}">${c.state}</span></td>` +
        `<td>${c.resolution ? `${c.resolution.width}×${c.resolution.height}` : '—'}</td><td>${f(c.fps)}</td><td>${f(c.msPerFrame)}</td>` +
        `<td>${bat}</td><td>${lat}</td><td>${clock}${lag}</td><td>${calCell}</td><td>${report}</td><td class="seen"></td></tr>`
      );
    })
    .join('');
  // the rows are replaced only when something but the ages changed, so links in them stay put while the ages tick
  const html = rows || '<tr><td colspan="12" class="hint">No camera has joined yet: scan a QR code under Setup with a phone.</td></tr>';
  const tbody = $('cameras').querySelector('tbody')!;
  if (tbody.dataset.html !== html) {
    tbody.innerHTML = html;
    tbody.dataset.html = html;
  }
  tbody.querySelectorAll('td.seen').forEach((td, i) => {
    const c = cams[i];
    const text = c.connected ? ago(c.lastSeenMs) : `offline, ${ago(c.lastSeenMs)}`;
    if (td.textContent !== text) td.textContent = text;
  });
}
