// Colours shared by the map, the timeline and the panels.
import type { CameraState } from '@roundel/protocol';

export const BACKGROUND = '#0f1419';
export const STATE_COLOURS: Record<CameraState, string> = {
  active: '#2ecc71',
  searching: '#f5a623',
  paused: '#5b8def',
  offline: '#e74c3c',
  uncalibrated: '#b46cff',
};
export const TARGET_COLOUR = '#ffe14d';
/** Opacity of a camera footprint's fill over the floor. */
export const FOOTPRINT_FILL_ALPHA = 0.22;

export function hexToRgb(hex: string): [number, number, number] {
  const n = parseInt(hex.slice(1), 16);
  return [(n >> 16) & 255, (n >> 8) & 255, n & 255];
}
