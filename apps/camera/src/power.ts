// Screen Wake Lock while tracking, and the battery state for `status` messages, where the browser offers them.
import type { Battery } from '@roundel/protocol';

interface BatteryManagerLike extends EventTarget {
  level: number;
  charging: boolean;
}

/** Keeps the screen on; re-acquires the lock when the page becomes visible again. Returns a release function. */
export function keepScreenOn(onChange: (held: boolean) => void): () => void {
  const wl = (
    navigator as Navigator & {
      wakeLock?: { request(type: 'screen'): Promise<{ release(): Promise<void>; addEventListener(t: string, f: () => void): void }> };
    }
  ).wakeLock;
  if (!wl) {
    onChange(false);
    return () => {};
  }
  let sentinel: { release(): Promise<void> } | null = null;
  let stopped = false;
  const acquire = async () => {
    if (stopped || document.visibilityState !== 'visible' || sentinel) return;
    try {
      const s = await wl.request('screen');
      sentinel = s;
      onChange(true);
      s.addEventListener('release', () => {
        sentinel = null;
        onChange(false);
      });
    } catch {
      onChange(false);
    }
  };
  const onVis = () => void acquire();
  document.addEventListener('visibilitychange', onVis);
  void acquire();
  return () => {
    stopped = true;
    document.removeEventListener('visibilitychange', onVis);
    void sentinel?.release();
  };
}

/** Live battery state (level 0..1, charging), or a getter that always returns undefined where getBattery is missing. */
export async function batteryMonitor(): Promise<() => Battery | undefined> {
  const get = (navigator as Navigator & { getBattery?: () => Promise<BatteryManagerLike> }).getBattery;
  if (!get) return () => undefined;
  try {
    const b = await get.call(navigator);
    return () => (Number.isFinite(b.level) ? { level: Math.min(1, Math.max(0, b.level)), charging: !!b.charging } : undefined);
  } catch {
    return () => undefined;
  }
}
