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

/** Velocity arrows (length = 1 s of travel, open head). */
export const VELOCITY_COLOUR = '#ff8c42';
/** Heading arrows (fixed length, filled head) from a marker's decoded orientation. */
export const HEADING_COLOUR = '#4dd0e1';
/** Marker ID badge: light box with dark text, so it does not read as the track name. */
export const ID_BADGE_FILL = '#e6edf3';
export const ID_BADGE_TEXT = '#0f1419';
/** Camera outlines proposed by a running registration (dashed, not yet accepted). */
export const PROPOSED_COLOUR = '#e6edf3';
/** Opacity of an overlap's progress colour over the floor while registering. */
export const OVERLAP_FILL_ALPHA = 0.55;
