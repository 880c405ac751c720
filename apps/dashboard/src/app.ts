// The dashboard's controller: the hub's messages into its state (config, cameras, poses, events), the map and the
// timeline, and the panels (setup, QR codes, registration, cameras, targets, recording, banners) that draw from it.
import type { HubLink, HubSocket } from '@roundel/client';
import type { CameraInfo, Cameras, Config, ConsumerToHub, HandoffEvent, HubToConsumer, Poses } from '@roundel/protocol';
import { renderBanners } from './banners.ts';
import { outline, modelOf } from './camera-outline.ts';
import { renderCameras } from './cameras-panel.ts';
import { $ } from './dom.ts';
import { legendHtml } from './legend.ts';
import { TRAIL_S, type MapCamera } from './map-types.ts';
import { MapView } from './map-view.ts';
import { QrCodes } from './qr-codes.ts';
import { RecordingPanel } from './recording-panel.ts';
import { RegistrationPanel } from './registration-panel.ts';
import { SetupPanel } from './setup-panel.ts';
import { renderTargets, wireTooltip } from './targets-panel.ts';
import { hooks, installHooks } from './test-hooks.ts';
import { Timeline } from './timeline.ts';

export class App {
  readonly map: MapView;
  readonly timeline: Timeline;
  readonly setup: SetupPanel;
  readonly qr: QrCodes;
  readonly registration: RegistrationPanel;
  readonly recording: RecordingPanel;
  config: Config | null = null;
  cameras: CameraInfo[] = [];
  camerasTimeMs = 0;
  /** hub clock − local clock, ms (from the newest hub timestamp). */
  private hubOffsetMs = 0;
  /** Smoothed pose latency per slot, ms. */
  readonly latencyBySlot = new Map<string, number>();
  private events: HandoffEvent[] = [];
  posesReceived = 0;
  private requestSeq = 0;
  /** Phones the hub refused lately (for the banners). */
  rejected: NonNullable<Cameras['rejected']> = [];
  /** Devices seen with a calibration in this tab (to tell "lost its calibration" from "never calibrated"). */
  readonly everCalibrated = new Set<string>();
  /** Clock offset per device when first seen and its newest value, ms (to spot drift the hub has not fitted yet). */
  readonly firstOffsetMs = new Map<string, number>();

  constructor(
    readonly conn: HubSocket<'hubToConsumer'>,
    readonly token: string,
  ) {
    const tpl = $('app-template') as HTMLTemplateElement;
    document.body.prepend(tpl.content.cloneNode(true));
    this.map = new MapView($<HTMLCanvasElement>('map'));
    this.setup = new SetupPanel(this);
    this.qr = new QrCodes(this);
    this.registration = new RegistrationPanel(this);
    this.recording = new RecordingPanel(this);
    this.timeline = new Timeline($<HTMLCanvasElement>('timeline'));
    $('tl-window').textContent = String(this.timeline.windowMs / 1000);
    $('legend').innerHTML = legendHtml();
    $('fit').onclick = () => this.map.fit(true);
    this.setup.wire();
    this.recording.wire();
    this.registration.wire();
    wireTooltip(this);
    void this.setup.probeFiles();
    void this.qr.renderTrust();
    this.map.onCameraDrop = (fromSlot, toSlot) => this.setup.moveSlotOwner(fromSlot, toSlot);
    setInterval(() => this.tick(), 500);
    installHooks(this);
  }

  hubNow(): number {
    return Date.now() + this.hubOffsetMs;
  }

  setLink(l: HubLink): void {
    const el = $('conn');
    el.textContent = l.kind === 'open' ? 'connected' : l.kind === 'waiting' ? `reconnecting (${l.reason})…` : l.kind;
    el.dataset.kind = l.kind;
  }

  onMessage(m: HubToConsumer): void {
    switch (m.type) {
      case 'welcome':
        this.hubOffsetMs = m.serverTimeMs - Date.now();
        // after a reconnect a run may have ended with the hub (restart): wait for its next progress message instead
        this.registration.onWelcome();
        break;
      case 'config':
        this.onConfig(m);
        break;
      case 'cameras':
        this.rejected = m.rejected ?? [];
        this.onCameras(m.cameras, m.timeMs);
        break;
      case 'poses':
        this.onPoses(m);
        break;
      case 'event':
        this.onEvent(m.event);
        break;
      case 'registration':
        this.registration.onMessage(m);
        break;
      case 'ack':
        this.registration.onAck(m.ref);
        // a rotated join token: every QR code shown is fetched again
        if (m.ref === 'rotateJoinToken') this.qr.reset();
        this.toast(`${m.ref} applied`, false);
        break;
      case 'error':
        this.registration.onError(m);
        // a refused setting: the forms show what the hub kept again
        if (m.ref === 'setSettings' && this.config) this.setup.fillForms(this.config);
        this.toast(`${m.ref ? m.ref + ': ' : ''}${m.code} — ${m.message}`, true);
        break;
      case 'pong':
        break;
    }
  }

  toast(text: string, error: boolean): void {
    const log = ((hooks.toasts as string[] | undefined) ??= []);
    log.push(`${error ? 'error' : 'info'}: ${text}`);
    if (log.length > 20) log.shift();
    const el = $('toast');
    el.textContent = text;
    el.dataset.error = String(error);
    clearTimeout((el as unknown as { _t?: number })._t);
    (el as unknown as { _t?: number })._t = window.setTimeout(() => (el.textContent = ''), 5000);
  }

  private onConfig(c: Config): void {
    const first = this.config === null;
    this.config = c;
    this.map.staleAfterMs = c.settings.handoff.lostTimeoutMs;
    this.map.slots = c.slots.map((s) => ({
      slot: s.slot,
      positionM: s.worldFromCamera ? [s.worldFromCamera.t[0], s.worldFromCamera.t[1]] : s.offsetM,
      empty: s.deviceId === null,
    }));
    this.setup.fillForms(c);
    this.setup.renderSlots();
    this.qr.render();
    this.recording.render();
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
      list.push({
        slot: c.slot,
        label: c.name ? `${c.slot} · ${c.name}` : c.slot,
        state,
        footprint,
        corners,
        positionM: [c.worldFromCamera.t[0], c.worldFromCamera.t[1]],
      });
      this.timeline.cameraState(c.slot, c.state, c.targetsInView, timeMs);
    }
    this.map.cameras = list;
    if (hadNone) this.map.fit();
    this.map.invalidate();
    renderCameras(this);
    this.setup.renderSlots();
    this.qr.render();
    renderBanners(this);
    if (this.registration.registration?.state === 'collecting') this.registration.render();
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
    for (const [id, t] of this.map.tracks)
      if (now - t.lastMs > drop) {
        this.map.tracks.delete(id);
        removed = true;
      }
    if (removed) this.map.invalidate();
    const fresh = [...this.map.tracks.values()].filter((t) => now - t.lastMs <= this.map.staleAfterMs).length;
    this.timeline.nowMs = now;
    this.timeline.targetCount(fresh, now);
    for (const c of this.cameras) if (c.slot) this.timeline.cameraState(c.slot, c.state, c.targetsInView, now);
    this.timeline.draw();
    $('tl-window').textContent = String(this.timeline.windowMs / 1000);
    $('summary').textContent = `${this.cameras.filter((c) => c.connected).length} cameras · ${fresh} targets`;
    renderCameras(this);
    renderTargets(this);
    renderBanners(this);
    this.recording.render();
  }

  send(m: ConsumerToHub): void {
    if (!this.conn.send(m)) this.toast('not connected to the hub; try again in a moment', true);
  }

  nextId(prefix: string): string {
    return `${prefix}${++this.requestSeq}`;
  }
}
