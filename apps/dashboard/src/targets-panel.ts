// The targets table (track, marker ID, position, heading, speed, cameras, age) and the map's hover tooltip.
import type { Poses } from '@roundel/protocol';
import type { App } from './app.ts';
import { $, esc } from './dom.ts';
import { headingDeg, headingOf, idConfidenceOf, idLabel, markerIdOf } from './targets.ts';

export function renderTargets(app: App): void {
  const now = app.hubNow();
  const rows = [...app.map.tracks.values()]
    .sort((a, b) => a.id.localeCompare(b.id, undefined, { numeric: true }))
    .slice(0, 200)
    .map((t) => {
      const p = t.pose;
      const id = markerIdOf(p),
        conf = idConfidenceOf(p),
        yaw = headingOf(p);
      const idCell =
        id === undefined ? '—' : `<span class="id-badge">${idLabel(id)}</span>${conf === undefined ? '' : ` ${Math.round(conf * 100)} %`}`;
      return (
        `<tr data-target="${esc(t.id)}"><td>${esc(t.id)}</td><td class="marker-id">${idCell}</td><td>${p.position[0].toFixed(2)}, ${p.position[1].toFixed(2)}</td>` +
        `<td class="heading">${yaw === undefined ? '—' : `${headingDeg(yaw).toFixed(0)}°`}</td><td>${Math.hypot(p.velocity[0], p.velocity[1]).toFixed(2)} m/s</td>` +
        `<td>${esc(p.cameras.join(' ') || '—')}</td><td>${Math.max(0, (now - t.lastMs) / 1000).toFixed(1)} s ago</td></tr>`
      );
    })
    .join('');
  const tbody = $('targets').querySelector('tbody')!;
  const html = rows || '<tr><td colspan="7" class="hint">No target tracked: put a marker under a camera.</td></tr>';
  if (tbody.dataset.html !== html) {
    tbody.innerHTML = html;
    tbody.dataset.html = html;
  }
}

/** Hovering targets on the map shows each one's track, marker ID, heading, position and speed (nearest first). */
export function wireTooltip(app: App): void {
  const canvas = app.map.canvas,
    tip = $('map-tip');
  const hide = () => {
    tip.hidden = true;
  };
  canvas.addEventListener('pointerleave', hide);
  canvas.addEventListener('pointermove', (e) => {
    if (e.buttons) {
      hide();
      return;
    }
    const r = canvas.getBoundingClientRect();
    const x = e.clientX - r.left,
      y = e.clientY - r.top;
    const tracks = app.map
      .targetsAt(x, y, 12)
      .slice(0, 6)
      .flatMap((id) => app.map.tracks.get(id) ?? []);
    if (!tracks.length) {
      hide();
      return;
    }
    tip.innerHTML = tracks.map((t) => `<div>${esc(targetSummary(t.pose))}</div>`).join('');
    tip.style.left = `${x + 14}px`;
    tip.style.top = `${y + 14}px`;
    tip.hidden = false;
  });
}

/** One line about a target for the map's tooltip. */
function targetSummary(p: Poses['targets'][number]): string {
  const id = markerIdOf(p),
    conf = idConfidenceOf(p),
    yaw = headingOf(p);
  return [
    p.targetId,
    id === undefined ? 'no marker ID' : `marker ID ${id}${conf === undefined ? '' : ` (${Math.round(conf * 100)} %)`}`,
    yaw === undefined ? 'no heading' : `heading ${headingDeg(yaw).toFixed(0)}°`,
    `x ${p.position[0].toFixed(2)} m, y ${p.position[1].toFixed(2)} m`,
    `${Math.hypot(p.velocity[0], p.velocity[1]).toFixed(2)} m/s`,
  ].join(' · ');
}
