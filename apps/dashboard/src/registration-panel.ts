// The registration (wanding) panel: start with thresholds, progress per overlap and per camera, guidance, accept or
// cancel, the hub's refusals in words; and the map's overlaps coloured by progress with the proposed outlines dashed.
import type { ConsumerToHub, ErrorMessage, RegistrationMessage } from '@roundel/protocol';
import type { App } from './app.ts';
import { modelOf, outline } from './camera-outline.ts';
import { $, esc } from './dom.ts';
import { clipConvex } from './footprint.ts';
import type { MapRegistration } from './map-types.ts';
import { guidance, neededOf, offsetFromTape, overlapColour, overlapFraction, overlapKey, type Needed } from './registration.ts';

const REGISTRATION_REQUESTS = new Set(['startRegistration', 'acceptRegistration', 'cancelRegistration']);

export class RegistrationPanel {
  /** Newest `registration` message from the hub (null before any). */
  registration: RegistrationMessage | null = null;
  /** Thresholds this page sent with its last startRegistration (null: started elsewhere, read from the hub's reasons). */
  regSent: Needed | null = null;
  /** Last registration request refused by the hub (or by this page's checks), in words. */
  regError: string | null = null;

  constructor(private app: App) {}

  /** After a reconnect a run may have ended with the hub (restart): wait for its next progress message instead. */
  onWelcome(): void {
    if (this.registration?.state === 'collecting') {
      this.registration = null;
      this.regSent = null;
      this.render();
    }
  }

  /** An ack of one of this panel's requests clears its error. */
  onAck(ref: string): void {
    if (REGISTRATION_REQUESTS.has(ref)) {
      this.regError = null;
      this.render();
    }
  }

  /** A refused registration request is named in the panel. */
  onError(m: ErrorMessage): void {
    if (m.ref && REGISTRATION_REQUESTS.has(m.ref)) {
      const why = m.message.startsWith(`${m.ref}: `) ? m.message.slice(m.ref.length + 2) : m.message;
      this.regError = `The hub refused ${m.ref}: ${why} (${m.code}).`;
      this.render();
    }
  }

  onMessage(m: RegistrationMessage): void {
    this.registration = m;
    if (m.state !== 'collecting') this.regSent = null;
    this.render();
  }

  wire(): void {
    const form = $<HTMLFormElement>('reg-form');
    form.onsubmit = (e) => {
      e.preventDefault();
      for (const input of form.querySelectorAll('input')) {
        const v = Number(input.value);
        if (input.value.trim() === '' || !input.checkValidity() || !Number.isFinite(v)) {
          const label = input.closest('label')?.firstChild?.textContent?.trim() ?? input.name;
          this.regError = `${label} must be ${input.step === '1' ? 'a whole number ' : ''}between ${input.min} and ${input.max}.`;
          this.render();
          return;
        }
      }
      const f = new FormData(form);
      const need: Needed = { pairs: Number(f.get('minPairs')), spreadM: Number(f.get('minSpreadMm')) / 1000 };
      this.regError = null;
      if (
        this.sendChecked({ type: 'startRegistration', requestId: this.app.nextId('reg'), minPairs: need.pairs, minSpreadM: need.spreadM })
      )
        this.regSent = need;
      this.render();
    };
    $('reg-accept').onclick = () => {
      this.sendChecked({ type: 'acceptRegistration', requestId: this.app.nextId('reg') });
    };
    $('reg-cancel').onclick = () => {
      this.sendChecked({ type: 'cancelRegistration', requestId: this.app.nextId('reg') });
    };
  }

  /** Sends a registration request; when the socket is down says so in the panel. */
  private sendChecked(m: ConsumerToHub): boolean {
    if (this.app.conn.send(m)) return true;
    this.regError = `Not connected to the hub: ${m.type} was not sent. Wait until the bar says "connected" and try again.`;
    this.render();
    return false;
  }

  /** The panel (state, guidance, overlaps, cameras, buttons) and the map's overlaps and dashed proposed outlines. */
  render(): void {
    const m = this.registration;
    const collecting = m?.state === 'collecting';
    const accept = $<HTMLButtonElement>('reg-accept'),
      cancel = $<HTMLButtonElement>('reg-cancel'),
      start = $<HTMLButtonElement>('reg-start');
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
      $('reg-guidance').textContent =
        'Press Start, then move a marker slowly through each overlap (shown on the map), across it, not in one spot.';
      $('reg-overlaps').querySelector('tbody')!.innerHTML = '';
      $('reg-cameras').querySelector('tbody')!.innerHTML = '';
      this.app.map.registration = null;
      this.app.map.invalidate();
      return;
    }
    const need = neededOf(m, this.regSent);
    const g = guidance(m, need);
    const readyOverlaps = m.overlaps.filter((o) => o.ready).length;
    const registered = m.cameras.filter((c) => c.registered).length;
    const time = new Date(m.timeMs).toLocaleTimeString();
    const state = $('reg-state');
    state.dataset.state = m.state;
    state.textContent =
      (m.state === 'collecting' ? `Collecting (${time})` : m.state === 'accepted' ? `Accepted at ${time}` : `Cancelled at ${time}`) +
      `: ${readyOverlaps} of ${m.overlaps.length} overlaps ready, ${registered} of ${m.cameras.length} cameras registered` +
      `${m.outliers ? `, ${m.outliers} outlier views rejected` : ''}. Each overlap needs ${need.pairs} views spread ${(need.spreadM * 1000).toFixed(0)} mm.`;
    $('reg-guidance').textContent = g.text;
    const mm = (x: number | null) => (x === null ? '—' : `${(x * 1000).toFixed(1)} mm`);
    const overlaps = m.overlaps
      .map((o) => {
        const key = overlapKey(o),
          colour = overlapColour(o, need),
          frac = overlapFraction(o, need);
        const short = o.ready
          ? 'ready'
          : o.pairs < need.pairs
            ? 'needs views'
            : o.spreadM < need.spreadM
              ? 'needs spread'
              : /residual/.test(o.reason)
                ? 'residual high'
                : 'collecting';
        return (
          `<tr data-overlap="${esc(key)}"${key === g.overlap && collecting ? ' class="guided"' : ''} data-ready="${o.ready}">` +
          `<td>${esc(o.a)} ↔ ${esc(o.b)}</td>` +
          `<td class="views"><span class="progress"><i style="width:${(frac * 100).toFixed(0)}%;background:${colour}"></i></span>${o.pairs} / ${need.pairs}${o.inliers !== o.pairs ? ` (${o.inliers})` : ''}</td>` +
          `<td class="spread">${(o.spreadM * 1000).toFixed(0)} / ${(need.spreadM * 1000).toFixed(0)} mm</td>` +
          `<td class="residual" title="${o.yawStdDeg === null ? 'not fitted yet' : `predicted yaw error ${o.yawStdDeg.toFixed(3)}° (1σ)`}">${mm(o.residualRmsM)}</td>` +
          `<td class="state ${o.ready ? 'ok' : 'wait'}" title="${esc(o.reason || 'ready')}">${short}</td></tr>`
        );
      })
      .join('');
    $('reg-overlaps').querySelector('tbody')!.innerHTML =
      overlaps || '<tr><td colspan="5" class="hint">No two registered slots are neighbours: add cameras next to r0c0.</td></tr>';
    const sign = (x: number, d: number) => `${x >= 0 ? '+' : '−'}${Math.abs(x).toFixed(d)}`;
    const slotInfo = new Map((this.app.config?.slots ?? []).map((x) => [x.slot, x]));
    $('reg-cameras').querySelector('tbody')!.innerHTML = m.cameras
      .map((c) => {
        const origin = c.slot === m.originSlot;
        const t = c.worldFromCamera.t;
        // offset from the tape grid (the hub reports the change from its starting pose, which is a previous registration when there is one)
        const info = slotInfo.get(c.slot);
        const d = info
          ? offsetFromTape(c.worldFromCamera, info.offsetM, this.app.config?.worldFrame.transform)
          : { dxM: c.deltaM[0], dyM: c.deltaM[1], dyawDeg: c.deltaYawDeg };
        const title = `proposed centre x ${t[0].toFixed(3)} m, y ${t[1].toFixed(3)} m; change from the starting pose ${sign(c.deltaM[0] * 1000, 1)}, ${sign(c.deltaM[1] * 1000, 1)} mm, ${sign(c.deltaYawDeg, 2)}°`;
        return (
          `<tr data-slot="${esc(c.slot)}" data-registered="${c.registered}" title="${esc(title)}"><td>${esc(c.slot)}</td>` +
          `<td class="${c.registered ? 'ok' : 'wait'}">${origin ? 'origin (fixed)' : c.registered ? 'registered' : 'not yet'}</td>` +
          `<td><span class="dx">${sign(d.dxM * 1000, 1)}</span>, <span class="dy">${sign(d.dyM * 1000, 1)}</span> mm</td>` +
          `<td class="dyaw">${sign(d.dyawDeg, 2)}°</td><td class="residual">${mm(c.residualRmsM)}</td><td>${c.pairs}</td></tr>`
        );
      })
      .join('');
    $('reg-overlaps').classList.toggle('ended', !collecting);
    $('reg-cameras').classList.toggle('ended', !collecting);
    // the map: overlaps of the cameras' current outlines coloured by progress, proposed outlines dashed
    if (!collecting) {
      this.app.map.registration = null;
      this.app.map.invalidate();
      return;
    }
    const bySlot = new Map(this.app.map.cameras.map((c) => [c.slot, c]));
    const camBySlot = new Map(this.app.cameras.filter((c) => c.slot).map((c) => [c.slot!, c]));
    const reg: MapRegistration = { overlaps: [], proposed: [] };
    for (const o of m.overlaps) {
      const a = bySlot.get(o.a),
        b = bySlot.get(o.b);
      if (!a || !b) continue;
      const label = o.ready ? 'ready' : `${o.pairs}/${need.pairs}`;
      reg.overlaps.push({
        key: overlapKey(o),
        polygon: clipConvex(a.corners, b.corners),
        colour: overlapColour(o, need),
        label,
        guided: overlapKey(o) === g.overlap,
      });
    }
    for (const c of m.cameras) {
      const info = camBySlot.get(c.slot);
      if (!info || c.slot === m.originSlot) continue;
      reg.proposed.push({ slot: c.slot, ...outline(modelOf(info), c.worldFromCamera) });
    }
    this.app.map.registration = reg;
    this.app.map.invalidate();
  }
}
