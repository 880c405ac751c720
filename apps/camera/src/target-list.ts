// The list of targets in view on the tracking screen: up to six with their camera-frame position; a tap folds it to a
// count when it covers markers.
import type { FrameResult } from './worker/messages.ts';

export class TargetList {
  private collapsed = false;

  constructor(private list: HTMLElement) {
    list.addEventListener('click', () => (this.collapsed = !this.collapsed));
  }

  render(targets: FrameResult['targets']): void {
    if (this.collapsed) {
      const li = document.createElement('li');
      li.textContent = targets.length ? `${targets.length} target${targets.length > 1 ? 's' : ''} ▸` : '';
      this.list.replaceChildren(...(targets.length ? [li] : []));
      return;
    }
    this.list.replaceChildren(
      ...targets.slice(0, 6).map((tg, i) => {
        const li = document.createElement('li');
        const p = tg.positionCam;
        li.textContent =
          `#${tg.id ?? i}  ` +
          (p ? `x ${p[0].toFixed(3)}  y ${p[1].toFixed(3)}  z ${p[2].toFixed(3)} m` : `u ${tg.u.toFixed(1)} v ${tg.v.toFixed(1)}`);
        return li;
      }),
    );
  }
}
