// The laptop dashboard: admin-token gate, live map, setup, registration (wanding), targets, cameras, hand-off timeline,
// recording and actionable warnings.
import type { CameraInfo, CameraModel, Cameras, Config, ConsumerToHub, GridConfig, HandoffEvent, HubToConsumer, Pose3, Poses, RegistrationMessage } from '@roundel/protocol';
import { DashboardConnection, type Link } from './connection.ts';
import { clipConvex, defaultCameraModel, floorFootprint } from './footprint.ts';
import { HEADING_PX, MapView, TRAIL_S, type MapCamera, type MapRegistration } from './map-view.ts';
import {
  BACKGROUND, FOOTPRINT_FILL_ALPHA, HEADING_COLOUR, ID_BADGE_FILL, ID_BADGE_TEXT, OVERLAP_FILL_ALPHA, PROPOSED_COLOUR, STATE_COLOURS, TARGET_COLOUR, VELOCITY_COLOUR,
} from './palette.ts';
import { guidance, neededOf, offsetFromTape, OVERLAP_COLOURS, overlapColour, overlapFraction, overlapKey, type Needed } from './registration.ts';
import { headingDeg, headingOf, idConfidenceOf, idLabel, markerIdOf } from './targets.ts';
import { Timeline } from './timeline.ts';
import './style.css';

const TOKEN_KEY = 'roundel.dashboard.adminToken';
const $ = <T extends HTMLElement = HTMLElement>(id: string) => document.getElementById(id) as T;
const esc = (s: string) => s.replace(/[&<>"']/g, (c) => `&#${c.charCodeAt(0)};`);
const hooks: Record<string, unknown> = { authenticated: false, gate: null };
(globalThis as unknown as { __roundelDashboard: unknown }).__roundelDashboard = hooks;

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
  showGate('This page needs the hub\'s admin token, and this tab has none.');
} else {
  let app: App | null = null;
  const wsUrl = `${location.protocol === 'http:' ? 'ws' : 'wss'}://${location.host}/ws`;
  const conn: DashboardConnection = new DashboardConnection({
    url: wsUrl,
    token,
    onLink(l: Link) {
      if (l.kind === 'refused') {
        sessionStorage.removeItem(TOKEN_KEY);
        app = null;
        const why = l.code === 'badToken' || l.code === 'notAuthenticated'
          ? 'The hub did not accept this admin token (it may be from another hub, or the hub\'s tokens were reset).'
          : `The hub refused this dashboard: ${l.code} — ${l.message}`;
        showGate(why);
        return;
      }
      if (l.kind === 'open' && !app) {
        $('gate').hidden = true;
        app = new App(conn, token);
        hooks.gate = null;
      }
      if (!app) showGate(l.kind === 'connecting' ? 'Connecting to the hub…' : `Waiting for the hub (${l.kind === 'waiting' ? l.reason : ''})…`);
      app?.setLink(l);
    },
    onMessage(m) { app?.onMessage(m); },
  });
  conn.start();
}

// ------------------------------------------------------------------------------------------------ the app

interface Banner { key: string; level: 'error' | 'warn'; text: string; action: string }

class App {
  private map: MapView;
  private timeline: Timeline;
  private config: Config | null = null;
  private cameras: CameraInfo[] = [];
  private camerasTimeMs = 0;
  /** hub clock − local clock, ms (from the newest hub timestamp). */
  private hubOffsetMs = 0;
  private latencyBySlot = new Map<string, number>();
  private events: HandoffEvent[] = [];
  private qr = new Map<string, Promise<{ url: string; svg: string }>>();
  private qrKey = '';
  private requestSeq = 0;
  private recordingSinceMs: number | null = null;
  private posesReceived = 0;
  private rejected: NonNullable<Cameras['rejected']> = [];
  /** Devices seen with a calibration in this tab (to tell "lost its calibration" from "never calibrated"). */
  private everCalibrated = new Set<string>();
  /** Clock offset per device when first seen and its newest value, ms (to spot drift the hub has not fitted yet). */
  private firstOffsetMs = new Map<string, number>();
  private recordings: RecordingEntry[] = [];
  private recordingsFetchedMs = 0;
  private lastRecordingActive: boolean | null = null;
  /** Newest `registration` message from the hub (null before any). */
  private registration: RegistrationMessage | null = null;
  /** Thresholds this page sent with its last startRegistration (null: started elsewhere, read from the hub's reasons). */
  private regSent: Needed | null = null;
  /** Last registration request refused by the hub (or by this page's checks), in words. */
  private regError: string | null = null;

  constructor(private conn: DashboardConnection, private token: string) {
    const tpl = $('app-template') as HTMLTemplateElement;
    document.body.prepend(tpl.content.cloneNode(true));
    this.map = new MapView($<HTMLCanvasElement>('map'));
    this.timeline = new Timeline($<HTMLCanvasElement>('timeline'));
    $('tl-window').textContent = String(this.timeline.windowMs / 1000);
    $('legend').innerHTML = legendHtml();
    $('fit').onclick = () => this.map.fit(true);
    this.wireSetup();
    this.wireRecording();
    this.wireRegistration();
    this.wireTooltip();
    this.probeFiles();
    this.renderTrustQr();
    this.map.onCameraDrop = (fromSlot, toSlot) => this.moveSlotOwner(fromSlot, toSlot);
    setInterval(() => this.tick(), 500);
    this.installHooks();
  }

  private hubNow(): number { return Date.now() + this.hubOffsetMs; }

  setLink(l: Link): void {
    const el = $('conn');
    el.textContent = l.kind === 'open' ? 'connected' : l.kind === 'waiting' ? `reconnecting (${l.reason})…` : l.kind;
    el.dataset.kind = l.kind;
  }

  onMessage(m: HubToConsumer): void {
    switch (m.type) {
      case 'welcome':
        this.hubOffsetMs = m.serverTimeMs - Date.now();
        // after a reconnect a run may have ended with the hub (restart): wait for its next progress message instead
        if (this.registration?.state === 'collecting') { this.registration = null; this.regSent = null; this.renderRegistration(); }
        break;
      case 'config': this.onConfig(m); break;
      case 'cameras': this.rejected = m.rejected ?? []; this.onCameras(m.cameras, m.timeMs); break;
      case 'poses': this.onPoses(m); break;
      case 'event': this.onEvent(m.event); break;
      case 'registration': this.onRegistration(m); break;
      case 'ack':
        if (REGISTRATION_REQUESTS.has(m.ref)) { this.regError = null; this.renderRegistration(); }
        // a rotated join token: every QR code shown is fetched again
        if (m.ref === 'rotateJoinToken') { this.qr.clear(); this.qrKey = ''; this.renderQr(); }
        this.toast(`${m.ref} applied`, false);
        break;
      case 'error':
        if (m.ref && REGISTRATION_REQUESTS.has(m.ref)) {
          const why = m.message.startsWith(`${m.ref}: `) ? m.message.slice(m.ref.length + 2) : m.message;
          this.regError = `The hub refused ${m.ref}: ${why} (${m.code}).`;
          this.renderRegistration();
        }
        // a refused setting: the forms show what the hub kept again
        if (m.ref === 'setSettings' && this.config) this.fillForms(this.config);
        this.toast(`${m.ref ? m.ref + ': ' : ''}${m.code} — ${m.message}`, true);
        break;
      case 'pong': break;
    }
  }

  private toast(text: string, error: boolean): void {
    const log = ((hooks.toasts as string[] | undefined) ??= []);
    log.push(`${error ? 'error' : 'info'}: ${text}`);
    if (log.length > 20) log.shift();
    const el = $('toast');
    el.textContent = text;
    el.dataset.error = String(error);
    clearTimeout((el as unknown as { _t?: number })._t);
    (el as unknown as { _t?: number })._t = window.setTimeout(() => (el.textContent = ''), 5000);
  }

  // ---------------------------------------------------------------------------------------------- messages

  private onConfig(c: Config): void {
    const first = this.config === null;
    this.config = c;
    this.map.staleAfterMs = c.settings.handoff.lostTimeoutMs;
    this.map.slots = c.slots.map((s) => ({ slot: s.slot, positionM: s.worldFromCamera ? [s.worldFromCamera.t[0], s.worldFromCamera.t[1]] : s.offsetM, empty: s.deviceId === null }));
    this.fillForms(c);
    this.renderSlots();
    this.renderQr();
    this.renderRecording();
    if (first) this.map.fit();
    this.map.invalidate();
  }

  private onCameras(cams: CameraInfo[], timeMs: number): void {
    this.cameras = cams;
    for (const c of cams) {
      if (c.calibration) this.everCalibrated.add(c.deviceId);
      if (c.clock && c.clock.samples > 0 && !this.firstOffsetMs.has(c.deviceId)) this.firstOffsetMs.set(c.deviceId, c.clock.offsetMs);
    }
    this.camerasTimeMs = timeMs;
    this.hubOffsetMs = timeMs - Date.now();
    const hadNone = this.map.cameras.length === 0;
    const list: MapCamera[] = [];
    for (const c of cams) {
      if (!c.slot || !c.worldFromCamera) continue;
      const { footprint, corners } = outline(modelOf(c), c.worldFromCamera);
      const state = c.calibration === null && c.state === 'uncalibrated' ? 'uncalibrated' : c.state;
      list.push({ slot: c.slot, label: c.name ? `${c.slot} · ${c.name}` : c.slot, state, footprint, corners, positionM: [c.worldFromCamera.t[0], c.worldFromCamera.t[1]] });
      this.timeline.cameraState(c.slot, c.state, c.targetsInView, timeMs);
    }
    this.map.cameras = list;
    if (hadNone) this.map.fit();
    this.map.invalidate();
    this.renderCameras();
    this.renderSlots();
    this.renderQr();
    this.renderBanners();
    if (this.registration?.state === 'collecting') this.renderRegistration();
  }

  private onPoses(m: Poses): void {
    this.posesReceived++;
    const map = this.map;
    map.hubNowMs = Math.max(map.hubNowMs, m.timeMs);
    for (const p of m.targets) {
      const t = p.timeMs ?? m.timeMs;
      let tr = map.tracks.get(p.targetId);
      if (!tr) map.tracks.set(p.targetId, (tr = { id: p.targetId, pose: p, lastMs: t, trail: [] }));
      tr.pose = p;
      tr.lastMs = t;
      tr.trail.push([t, p.position[0], p.position[1]]);
      const cut = m.timeMs - TRAIL_S * 1000;
      let k = 0;
      while (k < tr.trail.length && tr.trail[k][0] < cut) k++;
      if (k > 0) tr.trail.splice(0, k);
      for (const slot of p.cameras) {
        const prev = this.latencyBySlot.get(slot);
        this.latencyBySlot.set(slot, prev === undefined ? p.latencyMs : prev + 0.1 * (p.latencyMs - prev));
      }
    }
    map.invalidate();
  }

  private onEvent(e: HandoffEvent): void {
    // the old id of a renamed track gets no more poses: stop drawing it now rather than as a stale track for seconds
    if (e.kind === 'renamed' && e.targetId && this.map.tracks.delete(e.targetId)) this.map.invalidate();
    this.events.push(e);
    if (this.events.length > 500) this.events.splice(0, 250);
    this.timeline.event(e);
  }

  /** Twice a second: drop tracks the hub has dropped, extend the timeline, refresh ages and warnings. */
  private tick(): void {
    const now = this.hubNow();
    const drop = (this.config?.settings.fusion.dropTrackAfterMs ?? 5000) + 1000;
    let removed = false;
    for (const [id, t] of this.map.tracks) if (now - t.lastMs > drop) { this.map.tracks.delete(id); removed = true; }
    if (removed) this.map.invalidate();
    const fresh = [...this.map.tracks.values()].filter((t) => now - t.lastMs <= this.map.staleAfterMs).length;
    this.timeline.nowMs = now;
    this.timeline.targetCount(fresh, now);
    for (const c of this.cameras) if (c.slot) this.timeline.cameraState(c.slot, c.state, c.targetsInView, now);
    this.timeline.draw();
    $('tl-window').textContent = String(this.timeline.windowMs / 1000);
    $('summary').textContent = `${this.cameras.filter((c) => c.connected).length} cameras · ${fresh} targets`;
    this.renderCameras();
    this.renderTargets();
    this.renderBanners();
    this.renderRecording();
  }

  // ---------------------------------------------------------------------------------------------- panels

  private send(m: Parameters<DashboardConnection['send']>[0]): void {
    if (!this.conn.send(m)) this.toast('not connected to the hub; try again in a moment', true);
  }

  private nextId(prefix: string): string { return `${prefix}${++this.requestSeq}`; }

  private wireSetup(): void {
    const grid = $<HTMLFormElement>('grid-form');
    grid.onsubmit = (e) => {
      e.preventDefault();
      const f = new FormData(grid);
      const n = (k: string) => Number(f.get(k));
      const g: GridConfig = { rows: n('rows'), cols: n('cols'), spacingM: [n('sx'), n('sy')] };
      if (String(f.get('height') ?? '').trim() !== '') g.cameraHeightM = n('height');
      const offsets = parseOffsets(String(f.get('offsets') ?? ''), g.rows, g.cols);
      if (typeof offsets === 'string') { this.toast(offsets, true); return; }
      if (offsets) g.offsetsM = offsets;
      this.send({ type: 'setGrid', requestId: this.nextId('g'), grid: g });
    };
    // settings forms: each field is sent as soon as it changes; the hub refuses inconsistent values with a named error
    for (const [id, group] of [['handoff-form', 'handoff'], ['detector-form', 'detector']] as const) {
      const form = $<HTMLFormElement>(id);
      form.onsubmit = (e) => e.preventDefault();
      form.addEventListener('change', (e) => {
        const input = e.target as HTMLInputElement;
        const v = Number(input.value);
        if (input.value.trim() === '' || !input.checkValidity() || !Number.isFinite(v)) {
          this.toast(`${input.name} must be between ${input.min} and ${input.max}${input.step === '1' ? ' (a whole number)' : ''}`, true);
          return;
        }
        this.send({ type: 'setSettings', requestId: this.nextId('s'), [group]: { [input.name]: v } });
      });
    }
    $('slots').addEventListener('change', (e) => {
      const sel = e.target as HTMLSelectElement;
      if (!sel.dataset.device || !sel.value) return;
      this.send({ type: 'moveCamera', requestId: this.nextId('m'), deviceId: sel.dataset.device, slot: sel.value });
    });
    $('slots').addEventListener('click', (e) => {
      const slot = (e.target as HTMLElement).closest?.('button[data-rotate]')?.getAttribute('data-rotate');
      if (slot) this.send({ type: 'rotateJoinToken', requestId: this.nextId('q'), slot });
    });
    $('revoke-read').onclick = () => this.send({ type: 'rotateReadToken', requestId: this.nextId('q') });
    this.wireSlotDrag();
    $('print-qr').onclick = () => this.printQr();
    const wf = $<HTMLFormElement>('world-form');
    wf.onsubmit = (e) => {
      e.preventDefault();
      const f = new FormData(wf);
      const source = String(f.get('source')) === 'fourMarkers' ? 'fourMarkers' : 'originCamera';
      const originSlot = String(f.get('originSlot') || 'r0c0');
      if (source === 'originCamera') { this.send({ type: 'setWorldFrame', requestId: this.nextId('w'), worldFrame: { source, originSlot } }); return; }
      const ids = String(f.get('ids') ?? '').trim().split(/[\s,]+/).filter(Boolean);
      const size = String(f.get('size') ?? '').trim().split(/[\s,]+/).map(Number);
      if (ids.length !== 4) { this.toast('Markers: give four target ids, for (0,0) (1,0) (0,1) (1,1)', true); return; }
      if (size.length !== 2 || !size.every((x) => x > 0)) { this.toast('Size: give the rectangle\'s width and height in metres, e.g. 2.0 1.5', true); return; }
      this.send({ type: 'setWorldFrame', requestId: this.nextId('w'), worldFrame: { source, originSlot, targetIds: [ids[0], ids[1], ids[2], ids[3]], sizeM: [size[0], size[1]] } });
    };
  }

  private fillForms(c: Config): void {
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
    if (off && document.activeElement !== off) off.value = Object.entries(c.grid.offsetsM ?? {}).map(([k, v]) => `${k} ${v[0]} ${v[1]}`).join('\n');
    const wf = $<HTMLFormElement>('world-form');
    const os = wf.elements.namedItem('originSlot') as HTMLSelectElement;
    const src = wf.elements.namedItem('source') as HTMLSelectElement;
    if (document.activeElement !== src) src.value = c.worldFrame.source === 'fourMarkers' ? 'fourMarkers' : 'originCamera';
    if (document.activeElement !== os) {
      os.innerHTML = c.slots.map((s) => `<option value="${s.slot}">${s.slot}</option>`).join('');
      os.value = c.worldFrame.originSlot;
    }
    const tr = c.worldFrame.transform;
    $('world-now').textContent = `now: ${c.worldFrame.source === 'fourMarkers' ? `four markers ${c.worldFrame.targetIds?.join(' ') ?? ''}` : c.worldFrame.source === 'manual' ? 'manual' : `${c.worldFrame.originSlot}'s floor`}` +
      (tr ? `, offset ${tr.tx.toFixed(2)}, ${tr.ty.toFixed(2)} m, ${(tr.theta * 180 / Math.PI).toFixed(1)}°` : '');
    const h = $<HTMLFormElement>('handoff-form');
    for (const k of ['edgeThreshold', 'approachFrames', 'pauseAfterMisses', 'lostTimeoutMs'] as const) set(h, k, c.settings.handoff[k]);
    const d = $<HTMLFormElement>('detector-form');
    for (const k of ['outerDiameterM', 'innerDiameterM', 'idBits', 'idMinHamming', 'maxFps', 'maxTargets'] as const) set(d, k, c.settings.detector[k]);
    $('read-token').textContent = c.readToken ? `read token: ${c.readToken}` : '';
  }

  private renderSlots(): void {
    const c = this.config;
    if (!c) return;
    const byDevice = new Map(this.cameras.map((x) => [x.deviceId, x]));
    const options = c.slots.map((s) => s.slot);
    const html = c.slots.map((s) => {
      const cam = s.deviceId ? byDevice.get(s.deviceId) : undefined;
      const who = s.deviceId ? `${esc(cam?.name ?? s.deviceId)} <small>${esc(s.deviceId)}</small> <span class="state" style="color:${STATE_COLOURS[cam?.state ?? 'offline']}">${cam?.state ?? 'offline'}</span>` : '<em>empty</em>';
      const sel = s.deviceId
        ? `<select data-device="${esc(s.deviceId)}" aria-label="Move ${esc(s.deviceId)} to another slot"><option value="">—</option>${options.filter((o) => o !== s.slot).map((o) => `<option value="${o}">${o}</option>`).join('')}</select>`
        : '';
      const rotate = `<button type="button" data-rotate="${s.slot}" title="New join token for ${s.slot}; its old QR code stops working">New QR code</button>`;
      return `<tr data-slot="${s.slot}"${s.deviceId ? ` draggable="true" data-device="${esc(s.deviceId)}"` : ''}><td>${s.slot}</td><td>${who}</td><td>${sel}</td><td>${rotate}</td></tr>`;
    }).join('');
    const tbody = $('slots').querySelector('tbody')!;
    if (tbody.dataset.html !== html && !tbody.contains(document.activeElement)) { tbody.innerHTML = html; tbody.dataset.html = html; }
  }

  private joinInfo(slot: string): Promise<{ url: string; svg: string }> {
    let p = this.qr.get(slot);
    if (!p) {
      p = fetch(`/api/join/${encodeURIComponent(slot)}?token=${encodeURIComponent(this.token)}`).then(async (r) => {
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

  /** Moves the phone in `fromSlot` to `toSlot` (the hub swaps with a phone already there). */
  private moveSlotOwner(fromSlot: string, toSlot: string): void {
    const deviceId = this.config?.slots.find((s) => s.slot === fromSlot)?.deviceId;
    if (!deviceId) { this.toast(`slot ${fromSlot} has no phone to move`, true); return; }
    this.send({ type: 'moveCamera', requestId: this.nextId('m'), deviceId, slot: toSlot });
    this.toast(`moving ${deviceId} from ${fromSlot} to ${toSlot}…`, false);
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

  /** QR code of the hub's /trust page (LAN address), from the hub's own QR route. */
  private async renderTrustQr(): Promise<void> {
    const fig = $('trust-qr');
    try {
      const r = await fetch(`/api/trust?token=${encodeURIComponent(this.token)}`);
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

  private renderQr(): void {
    const c = this.config;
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
      this.joinInfo(slot).then((j) => {
        const svg = this.safeSvg(j.svg);
        const img = fig.querySelector('.qr-img')!;
        img.textContent = '';
        if (svg) img.append(svg);
        const a = fig.querySelector<HTMLAnchorElement>('.join-url')!;
        a.href = j.url;
        a.title = j.url;
        fig.dataset.url = j.url;
      }, (e: Error) => { fig.querySelector('.qr-img')!.textContent = e.message; });
    }
  }

  private async printQr(): Promise<void> {
    const c = this.config;
    if (!c) return;
    const sheet = $('print-sheet');
    sheet.innerHTML = '<h1>Roundel — join a camera slot</h1><p>Scan with the phone\'s camera app, mount the phone at the slot, landscape, looking down.</p>';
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

  private async probeFiles(): Promise<void> {
    // The hub generates the sheets on demand (/sheets/…); marker diameters follow the hub's detector settings.
    const names = ['markers-a4.pdf', 'markers-letter.pdf', 'calibration-a4.pdf', 'calibration-letter.pdf', 'markers-a4.svg', 'calibration-a4.svg'];
    const found: string[] = [];
    await Promise.all(names.map(async (n) => {
      try { if ((await fetch(`/sheets/${n}`, { method: 'HEAD' })).ok) found.push(n); } catch { /* not served */ }
    }));
    const ul = $('files');
    const li = document.createElement('li');
    li.innerHTML = found.length
      ? 'Printable sheets (print at 100 %, check the 100 mm scale bar): ' + names.filter((n) => found.includes(n)).map((n) => `<a href="/sheets/${n}" download>${n}</a>`).join(' · ')
      : 'This hub does not serve printable sheets; run <code>npm run sheets -- --out DIR</code> on the laptop instead.';
    ul.append(li);
  }

  // ---------------------------------------------------------------------------------------------- registration

  private onRegistration(m: RegistrationMessage): void {
    this.registration = m;
    if (m.state !== 'collecting') this.regSent = null;
    this.renderRegistration();
  }

  private wireRegistration(): void {
    const form = $<HTMLFormElement>('reg-form');
    form.onsubmit = (e) => {
      e.preventDefault();
      for (const input of form.querySelectorAll('input')) {
        const v = Number(input.value);
        if (input.value.trim() === '' || !input.checkValidity() || !Number.isFinite(v)) {
          const label = input.closest('label')?.firstChild?.textContent?.trim() ?? input.name;
          this.regError = `${label} must be ${input.step === '1' ? 'a whole number ' : ''}between ${input.min} and ${input.max}.`;
          this.renderRegistration();
          return;
        }
      }
      const f = new FormData(form);
      const need: Needed = { pairs: Number(f.get('minPairs')), spreadM: Number(f.get('minSpreadMm')) / 1000 };
      this.regError = null;
      if (this.sendChecked({ type: 'startRegistration', requestId: this.nextId('reg'), minPairs: need.pairs, minSpreadM: need.spreadM })) this.regSent = need;
      this.renderRegistration();
    };
    $('reg-accept').onclick = () => { this.sendChecked({ type: 'acceptRegistration', requestId: this.nextId('reg') }); };
    $('reg-cancel').onclick = () => { this.sendChecked({ type: 'cancelRegistration', requestId: this.nextId('reg') }); };
  }

  /** Sends a registration request; when the socket is down says so in the panel. */
  private sendChecked(m: ConsumerToHub): boolean {
    if (this.conn.send(m)) return true;
    this.regError = `Not connected to the hub: ${m.type} was not sent. Wait until the bar says "connected" and try again.`;
    this.renderRegistration();
    return false;
  }

  /** The panel (state, guidance, overlaps, cameras, buttons) and the map's overlaps and dashed proposed outlines. */
  private renderRegistration(): void {
    const m = this.registration;
    const collecting = m?.state === 'collecting';
    const accept = $<HTMLButtonElement>('reg-accept'), cancel = $<HTMLButtonElement>('reg-cancel'), start = $<HTMLButtonElement>('reg-start');
    accept.disabled = !(collecting && m.ready);
    cancel.disabled = !collecting;
    start.textContent = collecting ? 'Start again' : 'Start';
    start.title = collecting ? 'Discard what was collected and start over' : 'Collect simultaneous views of a marker in every overlap';
    const err = $('reg-error');
    err.hidden = this.regError === null;
    err.textContent = this.regError ?? '';
    if (!m) {
      $('reg-state').textContent = 'Not running.';
      $('reg-state').dataset.state = 'none';
      $('reg-guidance').textContent = 'Press Start, then move a marker slowly through each overlap (shown on the map), across it, not in one spot.';
      $('reg-overlaps').querySelector('tbody')!.innerHTML = '';
      $('reg-cameras').querySelector('tbody')!.innerHTML = '';
      this.map.registration = null;
      this.map.invalidate();
      return;
    }
    const need = neededOf(m, this.regSent);
    const g = guidance(m, need);
    const readyOverlaps = m.overlaps.filter((o) => o.ready).length;
    const registered = m.cameras.filter((c) => c.registered).length;
    const time = new Date(m.timeMs).toLocaleTimeString();
    const state = $('reg-state');
    state.dataset.state = m.state;
    state.textContent = (m.state === 'collecting' ? `Collecting (${time})` : m.state === 'accepted' ? `Accepted at ${time}` : `Cancelled at ${time}`) +
      `: ${readyOverlaps} of ${m.overlaps.length} overlaps ready, ${registered} of ${m.cameras.length} cameras registered` +
      `${m.outliers ? `, ${m.outliers} outlier views rejected` : ''}. Each overlap needs ${need.pairs} views spread ${(need.spreadM * 1000).toFixed(0)} mm.`;
    $('reg-guidance').textContent = g.text;
    const mm = (x: number | null) => (x === null ? '—' : `${(x * 1000).toFixed(1)} mm`);
    const overlaps = m.overlaps.map((o) => {
      const key = overlapKey(o), colour = overlapColour(o, need), frac = overlapFraction(o, need);
      const short = o.ready ? 'ready' : o.pairs < need.pairs ? 'needs views' : o.spreadM < need.spreadM ? 'needs spread' : /residual/.test(o.reason) ? 'residual high' : 'collecting';
      return `<tr data-overlap="${esc(key)}"${key === g.overlap && collecting ? ' class="guided"' : ''} data-ready="${o.ready}">` +
        `<td>${esc(o.a)} ↔ ${esc(o.b)}</td>` +
        `<td class="views"><span class="progress"><i style="width:${(frac * 100).toFixed(0)}%;background:${colour}"></i></span>${o.pairs} / ${need.pairs}${o.inliers !== o.pairs ? ` (${o.inliers})` : ''}</td>` +
        `<td class="spread">${(o.spreadM * 1000).toFixed(0)} / ${(need.spreadM * 1000).toFixed(0)} mm</td>` +
        `<td class="residual" title="${o.yawStdDeg === null ? 'not fitted yet' : `predicted yaw error ${o.yawStdDeg.toFixed(3)}° (1σ)`}">${mm(o.residualRmsM)}</td>` +
        `<td class="state ${o.ready ? 'ok' : 'wait'}" title="${esc(o.reason || 'ready')}">${short}</td></tr>`;
    }).join('');
    $('reg-overlaps').querySelector('tbody')!.innerHTML = overlaps || '<tr><td colspan="5" class="hint">No two registered slots are neighbours: add cameras next to r0c0.</td></tr>';
    const sign = (x: number, d: number) => `${x >= 0 ? '+' : '−'}${Math.abs(x).toFixed(d)}`;
    const slotInfo = new Map((this.config?.slots ?? []).map((x) => [x.slot, x]));
    $('reg-cameras').querySelector('tbody')!.innerHTML = m.cameras.map((c) => {
      const origin = c.slot === m.originSlot;
      const t = c.worldFromCamera.t;
      // offset from the tape grid (the hub reports the change from its starting pose, which is a previous registration when there is one)
      const info = slotInfo.get(c.slot);
      const d = info ? offsetFromTape(c.worldFromCamera, info.offsetM, this.config?.worldFrame.transform) : { dxM: c.deltaM[0], dyM: c.deltaM[1], dyawDeg: c.deltaYawDeg };
      const title = `proposed centre x ${t[0].toFixed(3)} m, y ${t[1].toFixed(3)} m; change from the starting pose ${sign(c.deltaM[0] * 1000, 1)}, ${sign(c.deltaM[1] * 1000, 1)} mm, ${sign(c.deltaYawDeg, 2)}°`;
      return `<tr data-slot="${esc(c.slot)}" data-registered="${c.registered}" title="${esc(title)}"><td>${esc(c.slot)}</td>` +
        `<td class="${c.registered ? 'ok' : 'wait'}">${origin ? 'origin (fixed)' : c.registered ? 'registered' : 'not yet'}</td>` +
        `<td><span class="dx">${sign(d.dxM * 1000, 1)}</span>, <span class="dy">${sign(d.dyM * 1000, 1)}</span> mm</td>` +
        `<td class="dyaw">${sign(d.dyawDeg, 2)}°</td><td class="residual">${mm(c.residualRmsM)}</td><td>${c.pairs}</td></tr>`;
    }).join('');
    $('reg-overlaps').classList.toggle('ended', !collecting);
    $('reg-cameras').classList.toggle('ended', !collecting);
    // the map: overlaps of the cameras' current outlines coloured by progress, proposed outlines dashed
    if (!collecting) { this.map.registration = null; this.map.invalidate(); return; }
    const bySlot = new Map(this.map.cameras.map((c) => [c.slot, c]));
    const camBySlot = new Map(this.cameras.filter((c) => c.slot).map((c) => [c.slot!, c]));
    const reg: MapRegistration = { overlaps: [], proposed: [] };
    for (const o of m.overlaps) {
      const a = bySlot.get(o.a), b = bySlot.get(o.b);
      if (!a || !b) continue;
      const label = o.ready ? 'ready' : `${o.pairs}/${need.pairs}`;
      reg.overlaps.push({ key: overlapKey(o), polygon: clipConvex(a.corners, b.corners), colour: overlapColour(o, need), label, guided: overlapKey(o) === g.overlap });
    }
    for (const c of m.cameras) {
      const info = camBySlot.get(c.slot);
      if (!info || c.slot === m.originSlot) continue;
      reg.proposed.push({ slot: c.slot, ...outline(modelOf(info), c.worldFromCamera) });
    }
    this.map.registration = reg;
    this.map.invalidate();
  }

  // ---------------------------------------------------------------------------------------------- targets

  private renderTargets(): void {
    const now = this.hubNow();
    const rows = [...this.map.tracks.values()].sort((a, b) => a.id.localeCompare(b.id, undefined, { numeric: true })).slice(0, 200).map((t) => {
      const p = t.pose;
      const id = markerIdOf(p), conf = idConfidenceOf(p), yaw = headingOf(p);
      const idCell = id === undefined ? '—' : `<span class="id-badge">${idLabel(id)}</span>${conf === undefined ? '' : ` ${Math.round(conf * 100)} %`}`;
      return `<tr data-target="${esc(t.id)}"><td>${esc(t.id)}</td><td class="marker-id">${idCell}</td><td>${p.position[0].toFixed(2)}, ${p.position[1].toFixed(2)}</td>` +
        `<td class="heading">${yaw === undefined ? '—' : `${headingDeg(yaw).toFixed(0)}°`}</td><td>${Math.hypot(p.velocity[0], p.velocity[1]).toFixed(2)} m/s</td>` +
        `<td>${esc(p.cameras.join(' ') || '—')}</td><td>${Math.max(0, (now - t.lastMs) / 1000).toFixed(1)} s ago</td></tr>`;
    }).join('');
    const tbody = $('targets').querySelector('tbody')!;
    const html = rows || '<tr><td colspan="7" class="hint">No target tracked: put a marker under a camera.</td></tr>';
    if (tbody.dataset.html !== html) { tbody.innerHTML = html; tbody.dataset.html = html; }
  }

  /** Hovering targets on the map shows each one's track, marker ID, heading, position and speed (nearest first). */
  private wireTooltip(): void {
    const canvas = this.map.canvas, tip = $('map-tip');
    const hide = () => { tip.hidden = true; };
    canvas.addEventListener('pointerleave', hide);
    canvas.addEventListener('pointermove', (e) => {
      if (e.buttons) { hide(); return; }
      const r = canvas.getBoundingClientRect();
      const x = e.clientX - r.left, y = e.clientY - r.top;
      const tracks = this.map.targetsAt(x, y, 12).slice(0, 6).flatMap((id) => this.map.tracks.get(id) ?? []);
      if (!tracks.length) { hide(); return; }
      tip.innerHTML = tracks.map((t) => `<div>${esc(targetSummary(t.pose))}</div>`).join('');
      tip.style.left = `${x + 14}px`;
      tip.style.top = `${y + 14}px`;
      tip.hidden = false;
    });
  }

  private renderCameras(): void {
    const now = this.hubNow();
    const ago = (t: number | null) => (t === null ? '—' : `${Math.max(0, (now - t) / 1000).toFixed(1)} s ago`);
    const f = (x: number | undefined, d = 1) => (x === undefined ? '—' : x.toFixed(d));
    const rows = [...this.cameras].sort((a, b) => (a.slot ?? '~').localeCompare(b.slot ?? '~')).map((c) => {
      const calFile = (format: string, label: string) => `<a class="cal-export" data-format="${format}" href="/api/calibrations/${encodeURIComponent(c.deviceId)}?format=${format}&resolution=${c.calibration!.width}x${c.calibration!.height}&token=${encodeURIComponent(this.token)}">${label}</a>`;
      const cal = c.calibration
        ? `yes, RMS ${c.calibration.rms.toFixed(2)} px (${c.calibration.views} views)<br><small>export: ${calFile('json', 'JSON')} · ${calFile('opencv-yaml', 'OpenCV YAML')} · ${calFile('opencv-xml', 'XML')} · ${calFile('ros-yaml', 'ROS')}</small>`
        : '<span class="warn">none</span>';
      const bat = c.battery ? `${Math.round(c.battery.level * 100)} %${c.battery.charging ? ' ⚡' : ''}` : '—';
      const lat = c.connected && c.slot && this.latencyBySlot.has(c.slot) ? `${this.latencyBySlot.get(c.slot)!.toFixed(0)} ms` : '—';
      const clock = c.clock
        ? `<span class="clock${clockTrouble(c) ? ' warn' : ''}" title="hub − phone clock; round trip of the best ping; drift">${c.clock.offsetMs >= 0 ? '+' : ''}${c.clock.offsetMs.toFixed(0)} ms` +
          `${c.clock.rttMs !== null ? `, RTT ${c.clock.rttMs.toFixed(1)} ms` : ''}${c.clock.driftMsPerMin !== null ? `, ${c.clock.driftMsPerMin.toFixed(1)} ms/min` : ''}</span>`
        : '—';
      const lag = c.lag
        ? `<br><span class="lag${c.lag.ms > LAG_WARN_MS ? ' warn' : ''}" title="how late its frames show the world behind the least late camera it overlaps with (measured in the overlaps, or solved with its registration). The hub corrects it once the camera is registered: its capture times are moved back by this, and its poses carry the time its frames show">frames ${c.lag.ms.toFixed(0)} ± ${Math.max(1, c.lag.stdMs).toFixed(0)} ms late${c.lag.ms >= 3 ? ', corrected once registered' : ''}</span>`
        : '';
      const report = c.deviceReport?.results.length
        ? `<span class="device-report">${c.deviceReport.results.map((r) => `${r.width}×${r.height}: ${r.fps.toFixed(0)} fps (${r.msPerFrame.toFixed(1)} ms)`).join('<br>')}</span>`
        : '—';
      const calCell = c.calibrationLost || (c.calibration === null && this.everCalibrated.has(c.deviceId)) ? '<span class="warn">lost (none at this resolution)</span>' : cal;
      return `<tr data-device="${esc(c.deviceId)}"><td>${c.slot ?? '—'}</td><td>${esc(c.name ?? c.deviceId)}</td>` +
        `<td><span class="state" style="color:${STATE_COLOURS[c.state]}">${c.state}</span></td>` +
        `<td>${c.resolution ? `${c.resolution.width}×${c.resolution.height}` : '—'}</td><td>${f(c.fps)}</td><td>${f(c.msPerFrame)}</td>` +
        `<td>${bat}</td><td>${lat}</td><td>${clock}${lag}</td><td>${calCell}</td><td>${report}</td><td>${c.connected ? ago(c.lastSeenMs) : `offline, ${ago(c.lastSeenMs)}`}</td></tr>`;
    }).join('');
    $('cameras').querySelector('tbody')!.innerHTML = rows || '<tr><td colspan="12" class="hint">No camera has joined yet: scan a QR code under Setup with a phone.</td></tr>';
  }

  private banners(): Banner[] {
    const out: Banner[] = [];
    const now = this.hubNow();
    const uncalibrated: string[] = [];
    for (const r of this.rejected) {
      if (now - r.timeMs > 120_000) continue;
      const who = `${r.name ? `${r.name} (${r.deviceId})` : r.deviceId}`;
      if (r.code === 'slotTaken') {
        out.push({ key: `rejected-${r.deviceId}-${r.slot ?? ''}`, level: 'error', text: `Two phones for slot ${r.slot}: the hub refused ${who} because ${r.heldBy ?? 'another phone'} holds it.`,
          action: `Scan the QR code of an empty slot with ${who} (or drag ${r.heldBy ?? 'the holder'} to another slot first); if ${r.heldBy ?? 'the holder'} was replaced, close its page.` });
      } else {
        out.push({ key: `rejected-${r.deviceId}-${r.slot ?? ''}`, level: 'error', text: `The hub refused camera ${who}${r.slot ? ` for slot ${r.slot}` : ''}: ${r.code} — ${r.message}.`,
          action: r.code === 'noFreeSlot' ? 'Every slot has a phone: add rows or columns to the grid, then scan the new slot\'s QR code.' : 'Scan a current QR code from Setup.' });
      }
    }
    for (const c of this.cameras) {
      const name = c.slot ? `${c.slot}${c.name ? ` (${c.name})` : ''}` : c.deviceId;
      if (c.connected && (c.calibrationLost || (c.calibration === null && this.everCalibrated.has(c.deviceId)))) {
        out.push({ key: `calibration-lost-${c.deviceId}`, level: 'error', text: `Camera ${name} lost its calibration${c.resolution ? ` (it now streams ${c.resolution.width}×${c.resolution.height}, which has none)` : ''}: its positions use a default lens.`,
          action: 'Set the phone back to the resolution it was calibrated at (menu → Settings), or calibrate it again at this one (menu → Calibrate).' });
      }
      const trouble = c.connected ? clockTrouble(c, this.firstOffsetMs.get(c.deviceId)) : null;
      if (trouble) {
        out.push({ key: `clock-${c.deviceId}`, level: 'warn', text: `Camera ${name}'s clock ${trouble}: latencies and fusion of its detections are off.`,
          action: 'Keep the phone on the same Wi-Fi close to the access point, turn off battery saver and automatic time changes, or reload its page to resync.' });
      }
      if (c.connected && c.lag && c.lag.ms > LAG_WARN_MS) {
        out.push({ key: `lag-${c.deviceId}`, level: 'warn', text: `Camera ${name}'s frames show the world ${c.lag.ms.toFixed(0)} ms later than its neighbours' do. The hub corrects this once the camera is registered (registration from the robots' passes solves it), but a lag that changes (a busy phone) cannot be corrected: the robot's position under it is then off by its speed × the change.`,
          action: 'Close other apps on the phone, turn off battery saver, lower its resolution or frame rate (menu → Settings), or reload its page.' });
      }
      if (c.connected && (c.calibrationLost || (c.calibration === null && this.everCalibrated.has(c.deviceId)))) continue;
      if (!c.connected && c.slot) {
        out.push({ key: `offline-${c.deviceId}`, level: 'error', text: `Camera ${name} is offline${c.lastSeenMs ? ` since ${new Date(c.lastSeenMs).toLocaleTimeString()}` : ''}.`,
          action: 'Check the phone: the Roundel page open, screen on, same Wi-Fi as the hub. If it still does not reconnect, scan its slot\'s QR code again.' });
      } else if (c.connected && (c.state === 'uncalibrated' || c.calibration === null)) uncalibrated.push(c.slot ?? c.deviceId);
    }
    if (uncalibrated.length) {
      out.push({ key: `uncalibrated-${uncalibrated.join('-')}`, level: 'warn',
        text: `${uncalibrated.length === 1 ? 'Camera' : `${uncalibrated.length} cameras`} ${uncalibrated.join(', ')} ${uncalibrated.length === 1 ? 'has' : 'have'} no calibration at its resolution: map outlines use a default lens.`,
        action: 'On each phone open the menu → Calibrate and film the printed calibration sheet from several angles.' });
    }
    const lostAfter = this.config?.settings.handoff.lostTimeoutMs ?? 1000;
    for (const t of this.map.tracks.values()) {
      const age = now - t.lastMs;
      if (age > Math.max(lostAfter, 1000)) {
        const p = t.pose.position;
        out.push({ key: `lost-${t.id}`, level: 'warn', text: `Target ${t.id} not seen for ${(age / 1000).toFixed(0)} s (last at x ${p[0].toFixed(2)} m, y ${p[1].toFixed(2)} m).`,
          action: 'Is the marker covered, flipped or outside every camera\'s view? Move it under a camera; the hub resumes the neighbouring cameras to find it.' });
      }
    }
    return out;
  }

  private renderBanners(): void {
    const list = this.banners();
    const html = list.map((b) => `<div class="banner ${b.level}" data-key="${esc(b.key)}"><b>${esc(b.text)}</b> ${esc(b.action)}</div>`).join('');
    const el = $('banners');
    if (el.dataset.html !== html) { el.innerHTML = html; el.dataset.html = html; }
    hooks.banners = list;
  }

  private wireRecording(): void {
    $('rec-button').onclick = () => {
      const active = this.config?.recording.active ?? false;
      this.send({ type: 'recording', requestId: this.nextId('r'), action: active ? 'stop' : 'start' });
    };
  }

  private renderRecording(): void {
    const r = this.config?.recording;
    if (!r) return;
    if (r.active && this.recordingSinceMs === null) this.recordingSinceMs = Date.now();
    if (!r.active) this.recordingSinceMs = null;
    $('rec-button').textContent = r.active ? 'Stop recording' : 'Start recording';
    $('rec-button').dataset.active = String(r.active);
    $('rec-state').textContent = r.active ? `● recording ${r.formats.join(' + ')} for ${Math.round((Date.now() - (this.recordingSinceMs ?? Date.now())) / 1000)} s` : 'not recording';
    $('rec-files').textContent = r.active && r.path
      ? `Writing ${r.path.replace(/^.*[\\/]/, '').replace(/\.(csv|mcap)$/, '')} (${r.formats.join(' + ')}) on the hub; download it here when it stops.`
      : 'Recordings are kept in the hub\'s data directory (recordings/); download them below (CSV for spreadsheets, MCAP for Foxglove).';
    const due = Date.now() - this.recordingsFetchedMs > (r.active ? 2000 : 30_000);
    if (this.lastRecordingActive !== r.active || due) {
      this.lastRecordingActive = r.active;
      this.recordingsFetchedMs = Date.now();
      void this.fetchRecordings();
    }
  }

  private async fetchRecordings(): Promise<void> {
    try {
      const res = await fetch(`/api/recordings?token=${encodeURIComponent(this.token)}`);
      if (!res.ok) throw new Error(`HTTP ${res.status}`);
      this.recordings = ((await res.json()) as { recordings: RecordingEntry[] }).recordings;
    } catch (e) {
      this.toast(`could not list recordings: ${(e as Error).message}`, true);
      return;
    }
    const tok = encodeURIComponent(this.token);
    const rows = this.recordings.slice(0, 20).map((e) => {
      const links = e.active ? '<em>recording…</em>' : e.files.map((f) => `<a class="download" data-format="${f.format}" href="/api/recordings/${encodeURIComponent(f.name)}?token=${tok}" download="${esc(f.name)}">${f.format.toUpperCase()}</a> <small>${formatBytes(f.bytes)}</small>`).join(' · ');
      return `<tr data-name="${esc(e.name)}"><td>${esc(e.name.replace(/^roundel-/, ''))}</td><td class="duration">${e.durationMs === null ? '—' : formatDuration(e.durationMs)}</td>` +
        `<td>${e.rows ?? '—'}</td><td class="size">${formatBytes(e.bytes)}</td><td>${links}</td></tr>`;
    }).join('');
    $('recordings-list').querySelector('tbody')!.innerHTML = rows || '<tr><td colspan="5" class="hint">No recordings yet.</td></tr>';
    hooks.recordings = this.recordings;
  }

  // ---------------------------------------------------------------------------------------------- test hooks

  private installHooks(): void {
    const map = this.map;
    const q = (xs: number[], p: number) => {
      if (!xs.length) return NaN;
      const s = [...xs].sort((a, b) => a - b);
      return s[Math.min(s.length - 1, Math.floor(p * s.length))];
    };
    Object.assign(hooks, {
      authenticated: true,
      gate: null,
      worldToScreen: (x: number, y: number) => map.worldToScreen(x, y),
      screenToWorld: (x: number, y: number) => map.screenToWorld(x, y),
      drawn: () => map.drawn,
      targets: () => Object.fromEntries([...map.tracks.values()].map((t) => [t.id, { position: t.pose.position, timeMs: t.lastMs }])),
      cameras: () => this.cameras,
      camerasTimeMs: () => this.camerasTimeMs,
      config: () => this.config,
      posesReceived: () => this.posesReceived,
      timeline: () => this.timeline.drawn,
      frameStats: () => {
        const s = map.stats;
        return { frames: s.frames, drawMs: { median: q(s.drawMs, 0.5), p95: q(s.drawMs, 0.95), max: q(s.drawMs, 1) }, intervalMs: { median: q(s.intervalsMs, 0.5), p95: q(s.intervalsMs, 0.95), max: q(s.intervalsMs, 1) } };
      },
      resetFrameStats: () => map.resetStats(),
      setContinuous: (on: boolean) => { map.continuous = on; map.invalidate(); },
      fit: () => map.fit(true),
      /** Median colour of the (2r+1)² CSS-pixel patch around (x, y) of the map canvas, [r, g, b]. */
      pixelAt: (x: number, y: number, r = 0) => {
        const ctx = map.canvas.getContext('2d')!;
        const dpr = map.canvas.width / map.canvas.getBoundingClientRect().width;
        const d = ctx.getImageData(Math.round((x - r) * dpr), Math.round((y - r) * dpr), Math.round((2 * r + 1) * dpr), Math.round((2 * r + 1) * dpr)).data;
        const ch = [0, 1, 2].map((k) => { const v: number[] = []; for (let i = k; i < d.length; i += 4) v.push(d[i]); return q(v, 0.5); });
        return ch;
      },
      palette: {
        states: STATE_COLOURS, target: TARGET_COLOUR, background: BACKGROUND, fillAlpha: FOOTPRINT_FILL_ALPHA,
        heading: HEADING_COLOUR, velocity: VELOCITY_COLOUR, idBadge: ID_BADGE_FILL, idText: ID_BADGE_TEXT, proposed: PROPOSED_COLOUR,
        overlaps: OVERLAP_COLOURS, overlapAlpha: OVERLAP_FILL_ALPHA, headingPx: HEADING_PX,
      },
      /** Newest registration message, the thresholds in force and the guidance sentence. */
      registration: () => {
        const m = this.registration;
        return m ? { message: m, needed: neededOf(m, this.regSent), guidance: guidance(m, neededOf(m, this.regSent)), error: this.regError } : { message: null, error: this.regError };
      },
      /** Sends a protocol message as this page (e.g. a request a stale second tab would send). */
      send: (m: ConsumerToHub) => this.conn.send(m),
    });
  }
}


// ------------------------------------------------------------------------------------------------ helpers

const REGISTRATION_REQUESTS = new Set(['startRegistration', 'acceptRegistration', 'cancelRegistration']);

/** A camera's lens: its calibration, else a default pinhole at its resolution. */
function modelOf(c: CameraInfo): CameraModel {
  const res = c.resolution ?? c.calibration ?? { width: 1280, height: 720 };
  return c.calibration ?? defaultCameraModel(res.width, res.height);
}

/** Floor outline (sampled along the edges when the lens distorts) and the four image-corner points of a camera at `pose`. */
function outline(model: CameraModel, pose: Pose3): { footprint: [number, number][]; corners: [number, number][] } {
  const distorted = model.k1 !== 0 || model.k2 !== 0 || model.k3 !== 0 || model.p1 !== 0 || model.p2 !== 0;
  const footprint = floorFootprint(model, pose, distorted ? 12 : 1);
  return { footprint, corners: distorted ? floorFootprint(model, pose, 1) : footprint };
}

/** One line about a target for the map's tooltip. */
function targetSummary(p: Poses['targets'][number]): string {
  const id = markerIdOf(p), conf = idConfidenceOf(p), yaw = headingOf(p);
  return [
    p.targetId,
    id === undefined ? 'no marker ID' : `marker ID ${id}${conf === undefined ? '' : ` (${Math.round(conf * 100)} %)`}`,
    yaw === undefined ? 'no heading' : `heading ${headingDeg(yaw).toFixed(0)}°`,
    `x ${p.position[0].toFixed(2)} m, y ${p.position[1].toFixed(2)} m`,
    `${Math.hypot(p.velocity[0], p.velocity[1]).toFixed(2)} m/s`,
  ].join(' · ');
}

/** Map legend: camera states, target, velocity and heading arrows, marker ID badge, registration overlaps and outlines. */
function legendHtml(): string {
  const arrow = (colour: string, filled: boolean) => `<svg width="22" height="10" aria-hidden="true"><line x1="1" y1="5" x2="${filled ? 14 : 20}" y2="5" stroke="${colour}" stroke-width="${filled ? 3 : 2}"/>` +
    (filled ? `<polygon points="21,5 13,1 13,9" fill="${colour}"/>` : `<polyline points="15,1 21,5 15,9" fill="none" stroke="${colour}" stroke-width="2"/>`) + '</svg>';
  return Object.entries(STATE_COLOURS).map(([k, c]) => `<span><i style="background:${c}"></i>${k}</span>`).join('') +
    `<span><i style="background:${TARGET_COLOUR};border-radius:50%"></i>target</span>` +
    `<span>${arrow(VELOCITY_COLOUR, false)}velocity (1 s)</span><span>${arrow(HEADING_COLOUR, true)}heading</span>` +
    `<span><b class="id-badge">#3</b>marker ID</span>` +
    `<span><i style="background:${OVERLAP_COLOURS.empty}"></i><i style="background:${OVERLAP_COLOURS.partial}"></i><i style="background:${OVERLAP_COLOURS.ready}"></i>overlap progress</span>` +
    `<span><svg width="22" height="10" aria-hidden="true"><line x1="0" y1="5" x2="22" y2="5" stroke="${PROPOSED_COLOUR}" stroke-width="1.5" stroke-dasharray="6 3"/></svg>proposed pose</span>`;
}

interface RecordingEntry {
  name: string; files: { format: 'csv' | 'mcap'; name: string; bytes: number }[]; bytes: number;
  durationMs: number | null; rows: number | null; modifiedMs: number; active: boolean;
}

function formatBytes(n: number): string {
  return n < 1024 ? `${n} B` : n < 1024 * 1024 ? `${(n / 1024).toFixed(1)} KB` : `${(n / 1024 / 1024).toFixed(1)} MB`;
}

function formatDuration(ms: number): string {
  const s = ms / 1000;
  return s < 60 ? `${s.toFixed(1)} s` : `${Math.floor(s / 60)} min ${Math.round(s % 60)} s`;
}

/** Round trip above this (ms) makes the offset uncertain by half of it. */
const CLOCK_RTT_WARN_MS = 100;
/** Offset drift above this (ms per minute), or a change of more than CLOCK_STEP_WARN_MS since first seen. */
const CLOCK_DRIFT_WARN_MS_PER_MIN = 2;
const CLOCK_STEP_WARN_MS = 50;

/** A camera whose frames show the world this much later than its neighbours' gets a warning, ms. */
const LAG_WARN_MS = 60;

/** What is wrong with a camera's clock, in words, or null. */
function clockTrouble(c: CameraInfo, firstOffsetMs?: number): string | null {
  const k = c.clock;
  if (!k || k.samples === 0) return null;
  if (k.driftMsPerMin !== null && Math.abs(k.driftMsPerMin) > CLOCK_DRIFT_WARN_MS_PER_MIN) return `drifts by ${k.driftMsPerMin.toFixed(1)} ms per minute against the hub's`;
  if (firstOffsetMs !== undefined && Math.abs(k.offsetMs - firstOffsetMs) > CLOCK_STEP_WARN_MS) return `jumped by ${(k.offsetMs - firstOffsetMs).toFixed(0)} ms since it joined`;
  if (k.rttMs !== null && k.rttMs > CLOCK_RTT_WARN_MS) return `cannot be synchronised well (ping round trip ${k.rttMs.toFixed(0)} ms)`;
  return null;
}

/**
 * Parses the per-slot offsets box: one `slot x y` per line (metres). Returns undefined when empty, or the error text.
 * Slots without a line keep their spacing position, so the whole table is filled from the spacing first.
 */
function parseOffsets(text: string, rows: number, cols: number): Record<string, [number, number]> | undefined | string {
  const lines = text.split('\n').map((l) => l.trim()).filter(Boolean);
  if (!lines.length) return undefined;
  const out: Record<string, [number, number]> = {};
  for (const l of lines) {
    const m = /^(r(\d{1,2})c(\d{1,2}))[\s,:]+(-?[\d.]+)[\s,]+(-?[\d.]+)$/.exec(l);
    if (!m) return `Per-slot offsets: "${l}" is not "slot x y", e.g. r0c1 2.2 0`;
    if (Number(m[2]) >= rows || Number(m[3]) >= cols) return `Per-slot offsets: ${m[1]} is outside the ${rows} × ${cols} grid`;
    const x = Number(m[4]), y = Number(m[5]);
    if (!Number.isFinite(x) || !Number.isFinite(y)) return `Per-slot offsets: ${m[1]} needs numbers for x and y`;
    out[m[1]] = [x, y];
  }
  return out;
}
