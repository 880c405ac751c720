// The recording panel: start/stop, what is being written, and the hub's recordings to download (CSV, MCAP).
import type { App } from './app.ts';
import { $, esc } from './dom.ts';
import { hooks } from './test-hooks.ts';

interface RecordingEntry {
  name: string;
  files: { format: 'csv' | 'mcap'; name: string; bytes: number }[];
  bytes: number;
  durationMs: number | null;
  rows: number | null;
  modifiedMs: number;
  active: boolean;
}

export class RecordingPanel {
  private recordingSinceMs: number | null = null;
  private recordings: RecordingEntry[] = [];
  private recordingsFetchedMs = 0;
  private lastRecordingActive: boolean | null = null;

  constructor(private app: App) {}

  wire(): void {
    $('rec-button').onclick = () => {
      const active = this.app.config?.recording.active ?? false;
      this.app.send({ type: 'recording', requestId: this.app.nextId('r'), action: active ? 'stop' : 'start' });
    };
  }

  render(): void {
    const r = this.app.config?.recording;
    if (!r) return;
    if (r.active && this.recordingSinceMs === null) this.recordingSinceMs = Date.now();
    if (!r.active) this.recordingSinceMs = null;
    $('rec-button').textContent = r.active ? 'Stop recording' : 'Start recording';
    $('rec-button').dataset.active = String(r.active);
    $('rec-state').textContent = r.active
      ? `● recording ${r.formats.join(' + ')} for ${Math.round((Date.now() - (this.recordingSinceMs ?? Date.now())) / 1000)} s`
      : 'not recording';
    $('rec-files').textContent =
      r.active && r.path
        ? `Writing ${r.path.replace(/^.*[\\/]/, '').replace(/\.(csv|mcap)$/, '')} (${r.formats.join(' + ')}) on the hub; download it here when it stops.`
        : "Recordings are kept in the hub's data directory (recordings/); download them below (CSV for spreadsheets, MCAP for Foxglove).";
    const due = Date.now() - this.recordingsFetchedMs > (r.active ? 2000 : 30_000);
    if (this.lastRecordingActive !== r.active || due) {
      this.lastRecordingActive = r.active;
      this.recordingsFetchedMs = Date.now();
      void this.fetchRecordings();
    }
  }

  private async fetchRecordings(): Promise<void> {
    try {
      const res = await fetch(`/api/recordings?token=${encodeURIComponent(this.app.token)}`);
      if (!res.ok) throw new Error(`HTTP ${res.status}`);
      this.recordings = ((await res.json()) as { recordings: RecordingEntry[] }).recordings;
    } catch (e) {
      this.app.toast(`could not list recordings: ${(e as Error).message}`, true);
      return;
    }
    const tok = encodeURIComponent(this.app.token);
    const rows = this.recordings
      .slice(0, 20)
      .map((e) => {
        const links = e.active
          ? '<em>recording…</em>'
          : e.files
              .map(
                (f) =>
                  `<a class="download" data-format="${f.format}" href="/api/recordings/${encodeURIComponent(f.name)}?token=${tok}" download="${esc(f.name)}">${f.format.toUpperCase()}</a> <small>${formatBytes(f.bytes)}</small>`,
              )
              .join(' · ');
        return (
          `<tr data-name="${esc(e.name)}"><td>${esc(e.name.replace(/^roundel-/, ''))}</td><td class="duration">${e.durationMs === null ? '—' : formatDuration(e.durationMs)}</td>` +
          `<td>${e.rows ?? '—'}</td><td class="size">${formatBytes(e.bytes)}</td><td>${links}</td></tr>`
        );
      })
      .join('');
    $('recordings-list').querySelector('tbody')!.innerHTML = rows || '<tr><td colspan="5" class="hint">No recordings yet.</td></tr>';
    hooks.recordings = this.recordings;
  }
}

function formatBytes(n: number): string {
  return n < 1024 ? `${n} B` : n < 1024 * 1024 ? `${(n / 1024).toFixed(1)} KB` : `${(n / 1024 / 1024).toFixed(1)} MB`;
}

function formatDuration(ms: number): string {
  const s = ms / 1000;
  return s < 60 ? `${s.toFixed(1)} s` : `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
}
