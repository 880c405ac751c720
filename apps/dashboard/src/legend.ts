// The map legend: camera states, target, velocity and heading arrows, marker ID badge, overlap progress, proposed pose.
import { HEADING_COLOUR, PROPOSED_COLOUR, STATE_COLOURS, TARGET_COLOUR, VELOCITY_COLOUR } from './palette.ts';
import { OVERLAP_COLOURS } from './registration.ts';

/** Map legend: camera states, target, velocity and heading arrows, marker ID badge, registration overlaps and outlines. */
export function legendHtml(): string {
  const arrow = (colour: string, filled: boolean) =>
    `<svg width="22" height="10" aria-hidden="true"><line x1="1" y1="5" x2="${filled ? 14 : 20}" y2="5" stroke="${colour}" stroke-width="${filled ? 3 : 2}"/>` +
    (filled
      ? `<polygon points="21,5 13,1 13,9" fill="${colour}"/>`
      : `<polyline points="15,1 21,5 15,9" fill="none" stroke="${colour}" stroke-width="2"/>`) +
    '</svg>';
  return (
    Object.entries(STATE_COLOURS)
      .map(([k, c]) => `<span><i style="background:${c}"></i>${k}</span>`)
      .join('') +
    `<span><i style="background:${TARGET_COLOUR};border-radius:50%"></i>target</span>` +
    `<span>${arrow(VELOCITY_COLOUR, false)}velocity (1 s)</span><span>${arrow(HEADING_COLOUR, true)}heading</span>` +
    `<span><b class="id-badge">#3</b>marker ID</span>` +
    `<span><i style="background:${OVERLAP_COLOURS.empty}"></i><i style="background:${OVERLAP_COLOURS.partial}"></i><i style="background:${OVERLAP_COLOURS.ready}"></i>overlap progress</span>` +
    `<span><svg width="22" height="10" aria-hidden="true"><line x1="0" y1="5" x2="22" y2="5" stroke="${PROPOSED_COLOUR}" stroke-width="1.5" stroke-dasharray="6 3"/></svg>proposed pose</span>`
  );
}
