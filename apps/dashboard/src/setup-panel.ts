// The setup panel: grid (rows, columns, spacing, height, per-slot offsets), world frame, hand-off and detector settings,
// the slot table (move a phone, drag rows, new join token), the read token and the printable sheets.
import type { Config, GridConfig } from '@roundel/protocol';
import type { App } from './app.ts';
import { $, esc } from './dom.ts';
import { STATE_COLOURS } from './palette.ts';

export class SetupPanel {
  constructor(private app: App) {}

  wire(): void {
    const grid = $<HTMLFormElement>('grid-form');
    grid.onsubmit = (e) => {
      e.preventDefault();
      const f = new FormData(grid);
      const n = (k: string) => Number(f.get(k));
      const g: GridConfig = { rows: n('rows'), cols: n('cols'), spacingM: [n('sx'), n('sy')] };
      if (String(f.get('height') ?? '').trim() !== '') g.cameraHeightM = n('height');
      const offsets = parseOffsets(String(f.get('offsets') ?? ''), g.rows, g.cols);
      if (typeof offsets === 'string') {
        this.app.toast(offsets, true);
        return;
      }
      if (offsets) g.offsetsM = offsets;
      this.app.send({ type: 'setGrid', requestId: this.app.nextId('g'), grid: g });
    };
    // settings forms: each field is sent as soon as it changes; the hub refuses inconsistent values with a named error
    for (const [id, group] of [
      ['handoff-form', 'handoff'],
      ['detector-form', 'detector'],
    ] as const) {
      const form = $<HTMLFormElement>(id);
      form.onsubmit = (e) => e.preventDefault();
      form.addEventListener('change', (e) => {
        const input = e.target as HTMLInputElement;
        const v = Number(input.value);
        if (input.value.trim() === '' || !input.checkValidity() || !Number.isFinite(v)) {
          this.app.toast(
            `${input.name} must be between ${input.min} and ${input.max}${input.step === '1' ? ' (a whole number)' : ''}`,
            true,
          );
          return;
        }
        this.app.send({ type: 'setSettings', requestId: this.app.nextId('s'), [group]: { [input.name]: v } });
      });
    }
    $('slots').addEventListener('change', (e) => {
      const sel = e.target as HTMLSelectElement;
      if (!sel.dataset.device || !sel.value) return;
      this.app.send({ type: 'moveCamera', requestId: this.app.nextId('m'), deviceId: sel.dataset.device, slot: sel.value });
    });
    $('slots').addEventListener('click', (e) => {
      const slot = (e.target as HTMLElement).closest?.('button[data-rotate]')?.getAttribute('data-rotate');
      if (slot) this.app.send({ type: 'rotateJoinToken', requestId: this.app.nextId('q'), slot });
    });
    $('revoke-read').onclick = () => this.app.send({ type: 'rotateReadToken', requestId: this.app.nextId('q') });
    this.wireSlotDrag();
    $('print-qr').onclick = () => this.app.qr.print();
    const wf = $<HTMLFormElement>('world-form');
    wf.onsubmit = (e) => {
      e.preventDefault();
      const f = new FormData(wf);
      const source = String(f.get('source')) === 'fourMarkers' ? 'fourMarkers' : 'originCamera';
      const originSlot = String(f.get('originSlot') || 'r0c0');
      if (source === 'originCamera') {
        this.app.send({ type: 'setWorldFrame', requestId: this.app.nextId('w'), worldFrame: { source, originSlot } });
        return;
      }
      const ids = String(f.get('ids') ?? '')
        .trim()
        .split(/[\s,]+/)
        .filter(Boolean);
      const size = String(f.get('size') ?? '')
        .trim()
        .split(/[\s,]+/)
        .map(Number);
      if (ids.length !== 4) {
        this.app.toast('Markers: give four target ids, for (0,0) (1,0) (0,1) (1,1)', true);
        return;
      }
      if (size.length !== 2 || !size.every((x) => x > 0)) {
        this.app.toast("Size: give the rectangle's width and height in metres, e.g. 2.0 1.5", true);
        return;
      }
      this.app.send({
        type: 'setWorldFrame',
        requestId: this.app.nextId('w'),
        worldFrame: { source, originSlot, targetIds: [ids[0], ids[1], ids[2], ids[3]], sizeM: [size[0], size[1]] },
      });
    };
  }

  fillForms(c: Config): void {
    const set = (form: HTMLFormElement, name: string, v: number | undefined) => {
      const el = form.elements.namedItem(name) as HTMLInputElement | null;
      if (el && document.activeElement !== el) el.value = v === undefined ? '' : String(v);
    };
    const g = $<HTMLFormElement>('grid-form');
    set(g, 'rows', c.grid.rows);
    set(g, 'cols', c.grid.cols);
    set(g, 'sx', c.grid.spacingM?.[0]);
    set(g, 'sy', c.grid.spacingM?.[1]);
    set(g, 'height', c.grid.cameraHeightM);
    const off = g.elements.namedItem('offsets') as HTMLTextAreaElement | null;
    if (off && document.activeElement !== off)
      off.value = Object.entries(c.grid.offsetsM ?? {})
        .map(([k, v]) => `${k} ${v[0]} ${v[1]}`)
        .join('\n');
    const wf = $<HTMLFormElement>('world-form');
    const os = wf.elements.namedItem('originSlot') as HTMLSelectElement;
    const src = wf.elements.namedItem('source') as HTMLSelectElement;
    if (document.activeElement !== src) src.value = c.worldFrame.source === 'fourMarkers' ? 'fourMarkers' : 'originCamera';
    if (document.activeElement !== os) {
      os.innerHTML = c.slots.map((s) => `<option value="${s.slot}">${s.slot}</option>`).join('');
      os.value = c.worldFrame.originSlot;
    }
    const tr = c.worldFrame.transform;
    $('world-now').textContent =
      `now: ${c.worldFrame.source === 'fourMarkers' ? `four markers ${c.worldFrame.targetIds?.join(' ') ?? ''}` : c.worldFrame.source === 'manual' ? 'manual' : `${c.worldFrame.originSlot}'s floor`}` +
      (tr ? `, offset ${tr.tx.toFixed(2)}, ${tr.ty.toFixed(2)} m, ${((tr.theta * 180) / Math.PI).toFixed(1)}°` : '');
    const h = $<HTMLFormElement>('handoff-form');
    for (const k of ['edgeThreshold', 'approachFrames', 'pauseAfterMisses', 'lostTimeoutMs'] as const) set(h, k, c.settings.handoff[k]);
    const d = $<HTMLFormElement>('detector-form');
    for (const k of ['outerDiameterM', 'innerDiameterM', 'idBits', 'idMinHamming', 'maxFps', 'maxTargets'] as const)
      set(d, k, c.settings.detector[k]);
    $('read-token').textContent = c.readToken ? `read token: ${c.readToken}` : '';
  }

  renderSlots(): void {
    const c = this.app.config;
    if (!c) return;
    const byDevice = new Map(this.app.cameras.map((x) => [x.deviceId, x]));
    const options = c.slots.map((s) => s.slot);
    const html = c.slots
      .map((s) => {
        const cam = s.deviceId ? byDevice.get(s.deviceId) : undefined;
        const who = s.deviceId
          ? `${esc(cam?.name ?? s.deviceId)} <small>${esc(s.deviceId)}</small> <span class="state" style="color:${STATE_COLOURS[cam?.state ?? 'offline']}">${cam?.state ?? 'offline'}</span>`
          : '<em>empty</em>';
        const sel = s.deviceId
          ? `<select data-device="${esc(s.deviceId)}" aria-label="Move ${esc(s.deviceId)} to another slot"><option value="">—</option>${options
              .filter((o) => o !== s.slot)
              .map((o) => `<option value="${o}">${o}</option>`)
              .join('')}</select>`
          : '';
        const rotate = `<button type="button" data-rotate="${s.slot}" title="New join token for ${s.slot}; its old QR code stops working">New QR code</button>`;
        return `<tr data-slot="${s.slot}"${s.deviceId ? ` draggable="true" data-device="${esc(s.deviceId)}"` : ''}><td>${s.slot}</td><td>${who}</td><td>${sel}</td><td>${rotate}</td></tr>`;
      })
      .join('');
    const tbody = $('slots').querySelector('tbody')!;
    if (tbody.dataset.html !== html && !tbody.contains(document.activeElement)) {
      tbody.innerHTML = html;
      tbody.dataset.html = html;
    }
  }

  /** Moves the phone in `fromSlot` to `toSlot` (the hub swaps with a phone already there). */
  moveSlotOwner(fromSlot: string, toSlot: string): void {
    const deviceId = this.app.config?.slots.find((s) => s.slot === fromSlot)?.deviceId;
    if (!deviceId) {
      this.app.toast(`slot ${fromSlot} has no phone to move`, true);
      return;
    }
    this.app.send({ type: 'moveCamera', requestId: this.app.nextId('m'), deviceId, slot: toSlot });
    this.app.toast(`moving ${deviceId} from ${fromSlot} to ${toSlot}…`, false);
  }

  /** HTML5 drag and drop in the slot table: drag a phone's row onto another slot's row. */
  private wireSlotDrag(): void {
    const table = $('slots');
    const rowOf = (e: Event) => (e.target as HTMLElement).closest?.('tr[data-slot]') as HTMLTableRowElement | null;
    const clear = () => table.querySelectorAll('.drop-target').forEach((r) => r.classList.remove('drop-target'));
    table.addEventListener('dragstart', (e) => {
      const row = rowOf(e);
      if (!row?.dataset.device || !e.dataTransfer) return;
      e.dataTransfer.setData('application/x-roundel-slot', row.dataset.slot!);
      e.dataTransfer.setData('text/plain', row.dataset.slot!);
      e.dataTransfer.effectAllowed = 'move';
    });
    table.addEventListener('dragover', (e) => {
      const row = rowOf(e);
      if (!row) return;
      e.preventDefault();
      if (e.dataTransfer) e.dataTransfer.dropEffect = 'move';
      clear();
      row.classList.add('drop-target');
    });
    table.addEventListener('dragleave', clear);
    table.addEventListener('dragend', clear);
    table.addEventListener('drop', (e) => {
      const row = rowOf(e);
      clear();
      if (!row || !e.dataTransfer) return;
      e.preventDefault();
      const from = e.dataTransfer.getData('application/x-roundel-slot') || e.dataTransfer.getData('text/plain');
      if (from && from !== row.dataset.slot) this.moveSlotOwner(from, row.dataset.slot!);
    });
  }

  async probeFiles(): Promise<void> {
    // The hub generates the sheets on demand (/sheets/…); marker diameters follow the hub's detector settings.
    const names = [
      'markers-a4.pdf',
      'markers-letter.pdf',
      'calibration-a4.pdf',
      'calibration-letter.pdf',
      'markers-a4.svg',
      'calibration-a4.svg',
    ];
    const found: string[] = [];
    await Promise.all(
      names.map(async (n) => {
        try {
          if ((await fetch(`/sheets/${n}`, { method: 'HEAD' })).ok) found.push(n);
        } catch {
          /* not served */
        }
      }),
    );
    const ul = $('files');
    const li = document.createElement('li');
    li.innerHTML = found.length
      ? 'Printable sheets (print at 100 %, check the 100 mm scale bar): ' +
        names
          .filter((n) => found.includes(n))
          .map((n) => `<a href="/sheets/${n}" download>${n}</a>`)
          .join(' · ')
      : 'This hub does not serve printable sheets; run <code>npm run sheets -- --out DIR</code> on the laptop instead.';
    ul.append(li);
  }
}

/**
 * Parses the per-slot offsets box: one `slot x y` per line (metres). Returns undefined when empty, or the error text.
 * Slots without a line keep their spacing position, so the whole table is filled from the spacing first.
 */
function parseOffsets(text: string, rows: number, cols: number): Record<string, [number, number]> | undefined | string {
  const lines = text
    .split('\n')
    .map((l) => l.trim())
    .filter(Boolean);
  if (!lines.length) return undefined;
  const out: Record<string, [number, number]> = {};
  for (const l of lines) {
    const m = /^(r(\d{1,2})c(\d{1,2}))[\s,:]+(-?[\d.]+)[\s,]+(-?[\d.]+)$/.exec(l);
    if (!m) return `Per-slot offsets: "${l}" is not "slot x y", e.g. r0c1 2.2 0`;
    if (Number(m[2]) >= rows || Number(m[3]) >= cols) return `Per-slot offsets: ${m[1]} is outside the ${rows} × ${cols} grid`;
    const x = Number(m[4]),
      y = Number(m[5]);
    if (!Number.isFinite(x) || !Number.isFinite(y)) return `Per-slot offsets: ${m[1]} needs numbers for x and y`;
    out[m[1]] = [x, y];
  }
  return out;
}
