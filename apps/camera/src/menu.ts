// The phone's menu: resolution, phone info, reconnect, device report, overlap check, level, calibration (open, import,
// export).
import { CALIBRATION_FILE_TYPES, CALIBRATION_FORMATS, exportCalibrationFile, importCalibrationText } from './calibration-file.ts';
import { openCalibration } from './calibration-screen.ts';
import { deviceReport } from './device-report.ts';
import { levelText, watchLevel } from './level.ts';
import * as store from './storage.ts';
import { hooks, reportError } from './test-hooks.ts';
import type { Tracker } from './tracking.ts';
import { $, notice } from './ui.ts';

export function wireMenu(t: Tracker): void {
  $('cal-open').addEventListener('click', () => startCalibration(t));
  if (new URLSearchParams(location.search).get('calibrate') === '1') startCalibration(t);

  const resSel = $<HTMLSelectElement>('resolution');
  const userRes = store.savedResolution();
  resSel.value = userRes ? `${userRes.width}x${userRes.height}` : 'hub';
  resSel.addEventListener('change', () => {
    const m = /^(\d+)x(\d+)$/.exec(resSel.value);
    store.saveResolution(m ? { width: Number(m[1]), height: Number(m[2]) } : null);
    void t.camera.restart();
  });
  $('menu-button').addEventListener('click', () => {
    $('menu').hidden = false;
    const { capture, calibration } = t;
    $('menu-info').textContent =
      `device ${hooks.deviceId} · ${capture ? `${capture.width}×${capture.height} @ ${capture.fps.toFixed(0)} fps via ${capture.path}` : 'no camera'} · ${calibration ? `calibrated (RMS ${calibration.rms.toFixed(3)} px, ${calibration.views} views)` : 'uncalibrated (default 60° lens model)'} · wake lock ${hooks.wakeLock ? 'on' : 'off'}${hooks.battery ? ` · battery ${(hooks.battery.level * 100).toFixed(0)}%${hooks.battery.charging ? ' charging' : ''}` : ''}`;
  });
  $('menu-close').addEventListener('click', () => ($('menu').hidden = true));
  $('reconnect').addEventListener('click', () => t.hub.reconnectNow());
  $('bench-button').addEventListener('click', () => void deviceReport(t));
  $('overlap-button').addEventListener('click', () => {
    const el = $('overlap');
    el.hidden = !el.hidden;
    hooks.overlap = el.hidden ? null : { left: false, right: false, top: false, bottom: false };
    $('menu').hidden = true;
  });
  let stopLevel: (() => void) | null = null;
  $('level-button').addEventListener('click', async () => {
    const el = $('level');
    if (stopLevel) {
      stopLevel();
      stopLevel = null;
      el.hidden = true;
      return;
    }
    stopLevel = await watchLevel((x) => {
      const l = levelText(x);
      el.hidden = false;
      el.textContent = l.text;
      el.className = l.level ? 'level ok' : 'level';
    });
    if (!stopLevel) notice('This browser gives no orientation sensor to the page.', 3000);
  });
  $('cal-import').addEventListener('click', () => $<HTMLInputElement>('cal-file').click());
  $<HTMLInputElement>('cal-file').addEventListener('change', async (ev) => {
    const input = ev.target as HTMLInputElement;
    const file = input.files?.[0];
    if (!file) return;
    const r = importCalibrationText(
      await file.text(),
      t.capture ? { width: t.capture.width, height: t.capture.height } : null,
      new Date().toISOString(),
    );
    input.value = '';
    hooks.calibrationImports.push(
      r.ok ? { ok: true, format: r.format, width: r.calibration.width, height: r.calibration.height } : { ok: false, message: r.message },
    );
    if (!r.ok) return notice(`Not a usable calibration file: ${r.message}`, 8000);
    t.useCalibration(r.calibration, true);
    notice(
      `${CALIBRATION_FILE_TYPES[r.format].label} calibration for ${r.calibration.width}×${r.calibration.height} imported (${r.rmsKnown ? `RMS ${r.calibration.rms.toFixed(3)} px` : 'the file gives no RMS'}).`,
      3000,
    );
  });
  $('cal-export').addEventListener('click', () => {
    if (!t.calibration) return notice('No calibration on this phone yet.', 3000);
    const f = exportCalibrationFile(t.calibration, $<HTMLSelectElement>('cal-export-format').value as (typeof CALIBRATION_FORMATS)[number]);
    const a = document.createElement('a');
    a.href = URL.createObjectURL(new Blob([f.text], { type: f.mime }));
    a.download = f.name;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  });
}

let closeCalibration: (() => void) | null = null;

/** The calibration screen (its own worker); tracking is paused locally while it is open. */
function startCalibration(t: Tracker): void {
  const cap = t.capture;
  if (closeCalibration) return;
  if (!cap) return notice('The camera is not running.', 3000);
  $('menu').hidden = true;
  t.calibrating = true;
  t.toWorker({ type: 'setPaused', paused: true });
  $('overlay').hidden = true;
  $('track').classList.add('calibrating');
  closeCalibration = openCalibration(
    {
      track: cap.track,
      width: cap.width,
      height: cap.height,
      onCalibrated: async (c) => {
        await store.storeCalibration(hooks.deviceId, c).catch((err: unknown) => reportError(`IndexedDB: ${String(err)}`));
        t.useCalibration(c, true);
      },
      onClose: () => {
        closeCalibration = null;
        t.calibrating = false;
        $('overlay').hidden = false;
        $('track').classList.remove('calibrating');
        t.toWorker({ type: 'setPaused', paused: t.paused });
      },
    },
    hooks.calibration,
  );
}
