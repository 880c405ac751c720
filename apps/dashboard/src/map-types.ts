// What the map draws (cameras, slots, tracks, a registration) and its drawing constants.
import type { CameraState, Pose } from '@roundel/protocol';

export interface MapCamera {
  slot: string;
  label: string;
  state: CameraState;
  /** Floor polygon, world metres (corners first when drawn from the four image corners). */
  footprint: [number, number][];
  /** Floor points of the image corners top-left, top-right, bottom-right, bottom-left, world metres. */
  corners: [number, number][];
  /** Camera centre projected on the floor, world metres. */
  positionM: [number, number];
}

export interface MapSlot {
  slot: string;
  positionM: [number, number];
  empty: boolean;
}

export interface Track {
  id: string;
  pose: Pose;
  /** Hub-clock time of the last estimate, ms. */
  lastMs: number;
  /** [hub ms, x, y] of recent estimates, oldest first. */
  trail: [number, number, number][];
}

/** Overlap of two cameras while registering: the floor both see, coloured by progress. */
export interface MapOverlap {
  key: string;
  polygon: [number, number][];
  colour: string;
  /** Short progress text drawn at its centre, e.g. "24/40". */
  label: string;
  /** The overlap the guidance points at (outlined). */
  guided: boolean;
}

/** A running registration on the map: overlaps by progress and each camera's proposed outline (dashed until accepted). */
export interface MapRegistration {
  overlaps: MapOverlap[];
  proposed: { slot: string; footprint: [number, number][]; corners: [number, number][] }[];
}

export interface DrawnTarget {
  x: number;
  y: number;
  timeMs: number;
  /** Decoded marker ID and its label box (CSS px), when the track has one. */
  markerId?: number;
  idBox?: { x: number; y: number; w: number; h: number; text: string };
  /** Heading (radians about world z) and the arrow tip, CSS px, when the pose has one. */
  yaw?: number;
  headingTip?: [number, number];
  /** Velocity arrow tip, CSS px, when drawn. */
  velocityTip?: [number, number];
}

export interface FrameStats {
  frames: number;
  drawMs: number[];
  intervalsMs: number[];
}

/** Seconds of trail kept behind each target. */
export const TRAIL_S = 3;
/** Covariance ellipses are drawn at this many standard deviations. */
export const ELLIPSE_SIGMA = 2;
/** Velocity arrows show where a target will be in this many seconds. */
export const ARROW_S = 1;
/** Heading arrows are this long, CSS px, whatever the speed. */
export const HEADING_PX = 30;
export const TARGET_RADIUS_PX = 6;
/** A camera's drag handle: the ring around its centre dot, CSS px; drops snap to a slot within DROP_RADIUS_PX. */
export const HANDLE_RADIUS_PX = 9;
export const DROP_RADIUS_PX = 60;
