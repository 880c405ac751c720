// Join QR codes: one per empty slot (from the hub's /api/join route), the hub's trust page QR code, and the printable
// sheet of them.
import type { App } from './app.ts';
import { $, esc } from './dom.ts';
import { hooks } from './test-hooks.ts';

export class QrCodes {
  private qr = new Map<string, Promise<{ url: string; svg: string }>>();
  private qrKey = '';

  constructor(private app: App) {}

  /** Forgets every QR code shown (a rotated join token): they are fetched again. */
  reset(): void {
    this.qr.clear();
    this.qrKey = '';
    this.render();
  }

  private joinInfo(slot: string): Promise<{ url: string; svg: string }> {
    let p = this.qr.get(slot);
    if (!p) {
      p = fetch(`/api/join/${encodeURIComponent(slot)}?token=${encodeURIComponent(this.app.token)}`).then(async (r) => {
        if (!r.ok) throw new Error(`join link for ${slot}: HTTP ${r.status}`);
        return (await r.json()) as { url: string; svg: string };
      });
      p.catch(() => this.qr.delete(slot));
      this.qr.set(slot, p);
    }
    return p;
  }

  /** SVG markup from the hub, reduced to the <svg> element (no scripts or handlers can come along). */
  private safeSvg(svg: string): SVGElement | null {
    const doc = new DOMParser().parseFromString(svg, 'image/svg+xml');
    const el = doc.documentElement;
    if (el.nodeName !== 'svg') return null;
    el.querySelectorAll('script,foreignObject').forEach((n) => n.remove());
    return document.importNode(el, true) as unknown as SVGElement;
  }

  /** QR code of the hub's /trust page (LAN address), from the hub's own QR route. */
  async renderTrust(): Promise<void> {
    const fig = $('trust-qr');
    try {
      const r = await fetch(`/api/trust?token=${encodeURIComponent(this.app.token)}`);
      if (!r.ok) throw new Error(`trust QR: HTTP ${r.status}`);
      const j = (await r.json()) as { url: string; svg: string };
      const img = fig.querySelector('.qr-img')!;
      img.textContent = '';
      const svg = this.safeSvg(j.svg);
      if (svg) img.append(svg);
      const a = fig.querySelector<HTMLAnchorElement>('.trust-url')!;
      a.href = j.url;
      a.title = j.url;
      fig.dataset.url = j.url;
    } catch (e) {
      fig.querySelector('.qr-img')!.textContent = (e as Error).message;
    }
  }

  render(): void {
    const c = this.app.config;
    if (!c) return;
    const empty = c.slots.filter((s) => s.deviceId === null).map((s) => s.slot);
    const key = empty.join(',') + '|' + c.slots.map((s) => s.slot).join(',');
    if (key === this.qrKey) return;
    if (this.qrKey.split('|')[1] !== key.split('|')[1]) this.qr.clear();
    this.qrKey = key;
    const box = $('qr-codes');
    box.innerHTML = empty.length ? '' : '<p class="hint">Every slot has a phone. Add rows or columns to the grid to join more.</p>';
    for (const slot of empty) {
      const fig = document.createElement('figure');
      fig.className = 'qr';
      fig.dataset.slot = slot;
      fig.innerHTML = `<div class="qr-img">…</div><figcaption><b>${slot}</b> <a class="join-url" target="_blank" rel="noopener">join link</a></figcaption>`;
      box.append(fig);
      this.joinInfo(slot).then(
        (j) => {
          const svg = this.safeSvg(j.svg);
          const img = fig.querySelector('.qr-img')!;
          img.textContent = '';
          if (svg) img.append(svg);
          const a = fig.querySelector<HTMLAnchorElement>('.join-url')!;
          a.href = j.url;
          a.title = j.url;
          fig.dataset.url = j.url;
        },
        (e: Error) => {
          fig.querySelector('.qr-img')!.textContent = e.message;
        },
      );
    }
  }

  async print(): Promise<void> {
    const c = this.app.config;
    if (!c) return;
    const sheet = $('print-sheet');
    sheet.innerHTML =
      "<h1>Roundel — join a camera slot</h1><p>Scan with the phone's camera app, mount the phone at the slot, landscape, looking down.</p>";
    const grid = document.createElement('div');
    grid.className = 'print-grid';
    sheet.append(grid);
    const slots = c.slots.filter((s) => s.deviceId === null).map((s) => s.slot);
    for (const slot of slots.length ? slots : c.slots.map((s) => s.slot)) {
      const j = await this.joinInfo(slot);
      const fig = document.createElement('figure');
      fig.dataset.slot = slot;
      const svg = this.safeSvg(j.svg);
      if (svg) fig.append(svg);
      const cap = document.createElement('figcaption');
      cap.innerHTML = `<b>${slot}</b><br><small>${esc(j.url)}</small>`;
      fig.append(cap);
      grid.append(fig);
    }
    hooks.printSheetReady = true;
    if (!(hooks as { noPrintDialog?: boolean }).noPrintDialog) window.print();
  }
}
