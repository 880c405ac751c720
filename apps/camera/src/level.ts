// Placement aid: a spirit level from DeviceOrientation, so every phone of a grid looks straight down at the floor.

export interface Tilt {
  /** Rotation about the device's x axis (front-back) and y axis (left-right) away from lying flat, degrees. */
  pitchDeg: number;
  rollDeg: number;
}

/** Within this many degrees of flat on both axes the level shows green. */
export const LEVEL_TOLERANCE_DEG = 2;

/**
 * Calls `onTilt` with the phone's tilt from flat (camera facing the floor). iOS asks for permission, which needs a
 * user gesture, so call this from a click handler there. Returns a stop function, or null when there is no sensor.
 */
export async function watchLevel(onTilt: (t: Tilt) => void): Promise<(() => void) | null> {
  const DOE = (globalThis as unknown as { DeviceOrientationEvent?: { requestPermission?: () => Promise<string> } }).DeviceOrientationEvent;
  if (!DOE) return null;
  if (typeof DOE.requestPermission === 'function') {
    try {
      if ((await DOE.requestPermission()) !== 'granted') return null;
    } catch {
      return null;
    }
  }
  const onEvent = (e: DeviceOrientationEvent) => {
    if (e.beta === null || e.gamma === null) return;
    onTilt({ pitchDeg: e.beta, rollDeg: e.gamma });
  };
  window.addEventListener('deviceorientation', onEvent);
  return () => window.removeEventListener('deviceorientation', onEvent);
}

export function levelText(t: Tilt): { text: string; level: boolean } {
  const level = Math.abs(t.pitchDeg) <= LEVEL_TOLERANCE_DEG && Math.abs(t.rollDeg) <= LEVEL_TOLERANCE_DEG;
  return { text: `level ${t.pitchDeg.toFixed(1)}° / ${t.rollDeg.toFixed(1)}°`, level };
}
