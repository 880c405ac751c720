// Grid of camera slots: each slot's pose in the world and which neighbour lies beyond each frame edge.
import type { GridConfig as WireGrid, Pose2 } from '@roundel/protocol';
import type { Pose3, Vec3 } from '@roundel/geometry';

export type Edge = 'left' | 'right' | 'top' | 'bottom';
export const EDGES: readonly Edge[] = ['left', 'right', 'top', 'bottom'];

/** Camera height used when the grid has no cameraHeightM, metres; only the z of world positions depends on it. */
export const DEFAULT_CAMERA_HEIGHT_M = 2;

export interface Slot {
  slotId: string;
  row: number;
  col: number;
  /** Floor offset from the origin camera r0c0 in the origin camera's floor frame [x, y], metres. */
  offsetM: [number, number];
  /** `world ← camera` (camera optical frame: x right, y down, z forward). */
  worldFromCamera: Pose3;
  /** Neighbour slot beyond each edge of this camera's frame (absent at the border of the grid). */
  edgeNeighbours: Partial<Record<Edge, string>>;
  /** Diagonal neighbours keyed by the two edges they lie beyond: 'top+left', 'top+right', 'bottom+left', 'bottom+right'. */
  cornerNeighbours: Record<string, string>;
  /** Diagonal neighbours with the two edges they lie beyond (same as cornerNeighbours, precomputed). */
  corners: { vertical: Edge; horizontal: Edge; slotId: string }[];
  /** This slot and the (up to) 8 slots around it. */
  around: string[];
}

export function slotName(row: number, col: number): string { return `r${row}c${col}`; }

export function parseSlot(slotId: string): { row: number; col: number } | undefined {
  const m = /^r(\d{1,2})c(\d{1,2})$/.exec(slotId);
  return m ? { row: Number(m[1]), col: Number(m[2]) } : undefined;
}

/** Camera looking straight down, landscape: image u along world +x, image v along world −y, optical axis along −z (the thesis's arrangement). */
export const DOWNWARD_R: readonly number[] = Object.freeze([1, 0, 0, 0, -1, 0, 0, 0, -1]);

/** Pose2 in the floor plane as a Pose3 (rotation about z). */
export function pose2To3(p: Pose2): Pose3 {
  const c = Math.cos(p.theta), s = Math.sin(p.theta);
  return { R: [c, -s, 0, s, c, 0, 0, 0, 1], t: [p.tx, p.ty, 0] };
}

export function composePose(a: Pose3, b: Pose3): Pose3 {
  const R = new Array<number>(9);
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) R[i * 3 + j] = a.R[i * 3] * b.R[j] + a.R[i * 3 + 1] * b.R[3 + j] + a.R[i * 3 + 2] * b.R[6 + j];
  const t: Vec3 = [0, 0, 0];
  for (let i = 0; i < 3; i++) t[i] = a.R[i * 3] * b.t[0] + a.R[i * 3 + 1] * b.t[1] + a.R[i * 3 + 2] * b.t[2] + a.t[i];
  return { R, t };
}

/** Earlier shape of this module's grid (no caller builds it any more); prefer the protocol GridConfig. */
export interface GridConfig {
  rows: number;
  cols: number;
  spacingM: number | { x: number; y: number };
  heightM?: number;
  offsets?: Record<string, [number, number]>;
  poses?: Record<string, Pose3>;
}

function fromLegacy(g: WireGrid | GridConfig): { grid: WireGrid; poses: Map<string, Pose3> } | undefined {
  const l = g as GridConfig;
  if (!l || (typeof l.spacingM !== 'number' && (typeof l.spacingM !== 'object' || Array.isArray(l.spacingM))) ) return undefined;
  const sp = typeof l.spacingM === 'number' ? [l.spacingM, l.spacingM] as [number, number] : [l.spacingM.x, l.spacingM.y] as [number, number];
  const grid: WireGrid = { rows: l.rows, cols: l.cols, spacingM: sp };
  if (l.heightM !== undefined) grid.cameraHeightM = l.heightM;
  if (l.offsets) grid.offsetsM = l.offsets;
  return { grid, poses: new Map(Object.entries(l.poses ?? {})) };
}

function checkNumber(name: string, v: unknown, min: number, max: number, integer = false): void {
  if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max || (integer && !Number.isInteger(v)))
    throw new Error(`grid.${name} must be ${integer ? 'an integer' : 'a number'} in [${min}, ${max}], got ${JSON.stringify(v)}`);
}

/** Checks a grid (same rules as @roundel/protocol GridConfig) and throws an Error naming the bad field. */
export function validateGrid(grid: WireGrid): WireGrid {
  if (!grid || typeof grid !== 'object') throw new Error('grid must be an object { rows, cols, spacingM | offsetsM }');
  checkNumber('rows', grid.rows, 1, 32, true);
  checkNumber('cols', grid.cols, 1, 32, true);
  if (grid.spacingM !== undefined) {
    if (!Array.isArray(grid.spacingM) || grid.spacingM.length !== 2) throw new Error('grid.spacingM must be [x, y] in metres');
    checkNumber('spacingM[0]', grid.spacingM[0], 0, 1000);
    checkNumber('spacingM[1]', grid.spacingM[1], 0, 1000);
  }
  if (grid.cameraHeightM !== undefined) checkNumber('cameraHeightM', grid.cameraHeightM, 0, 1000);
  for (const [slot, off] of Object.entries(grid.offsetsM ?? {})) {
    const p = parseSlot(slot);
    if (!p || p.row >= grid.rows || p.col >= grid.cols) throw new Error(`grid.offsetsM key "${slot}" must be a slot inside ${grid.rows} × ${grid.cols} (like r0c1)`);
    if (!Array.isArray(off) || off.length !== 2 || !off.every(Number.isFinite)) throw new Error(`grid.offsetsM.${slot} must be [x, y] in metres`);
  }
  if (grid.spacingM === undefined)
    for (let r = 0; r < grid.rows; r++)
      for (let c = 0; c < grid.cols; c++)
        if (!grid.offsetsM?.[slotName(r, c)]) throw new Error(`grid.offsetsM.${slotName(r, c)} is missing and grid.spacingM is not set`);
  return grid;
}

/**
 * Slots of a grid. `worldFromGrid` maps the origin camera's floor frame into the world (the world frame; identity by
 * default); `registered` gives explicit `world ← camera` poses that override the grid layout for those slots.
 */
export function buildSlots(input: WireGrid | GridConfig, worldFromGrid?: Pose3, registered?: ReadonlyMap<string, Pose3>): Map<string, Slot> {
  const legacy = fromLegacy(input);
  const grid = legacy ? legacy.grid : (input as WireGrid);
  if (legacy && !registered) registered = legacy.poses;
  validateGrid(grid);
  const [sx, sy] = grid.spacingM ?? [0, 0];
  const h = grid.cameraHeightM ?? DEFAULT_CAMERA_HEIGHT_M;
  const slots = new Map<string, Slot>();
  const inside = (r: number, c: number) => r >= 0 && c >= 0 && r < grid.rows && c < grid.cols;
  for (let r = 0; r < grid.rows; r++)
    for (let c = 0; c < grid.cols; c++) {
      const slotId = slotName(r, c);
      const given = grid.offsetsM?.[slotId];
      const offsetM: [number, number] = given ? [given[0], given[1]] : [c * sx, -r * sy];
      let worldFromCamera: Pose3 = { R: [...DOWNWARD_R], t: [offsetM[0], offsetM[1], h] };
      if (worldFromGrid) worldFromCamera = composePose(worldFromGrid, worldFromCamera);
      const reg = registered?.get(slotId);
      if (reg) worldFromCamera = validatePose(reg, `pose of ${slotId}`);
      const edgeNeighbours: Partial<Record<Edge, string>> = {};
      if (inside(r, c - 1)) edgeNeighbours.left = slotName(r, c - 1);
      if (inside(r, c + 1)) edgeNeighbours.right = slotName(r, c + 1);
      if (inside(r - 1, c)) edgeNeighbours.top = slotName(r - 1, c);
      if (inside(r + 1, c)) edgeNeighbours.bottom = slotName(r + 1, c);
      const cornerNeighbours: Record<string, string> = {};
      for (const [dr, v] of [[-1, 'top'], [1, 'bottom']] as const)
        for (const [dc, u] of [[-1, 'left'], [1, 'right']] as const)
          if (inside(r + dr, c + dc)) cornerNeighbours[`${v}+${u}`] = slotName(r + dr, c + dc);
      const corners = Object.entries(cornerNeighbours).map(([k, id]) => {
        const [vertical, horizontal] = k.split('+') as [Edge, Edge];
        return { vertical, horizontal, slotId: id };
      });
      const around: string[] = [];
      for (let dr = -1; dr <= 1; dr++) for (let dc = -1; dc <= 1; dc++) if (inside(r + dr, c + dc)) around.push(slotName(r + dr, c + dc));
      slots.set(slotId, { slotId, row: r, col: c, offsetM, worldFromCamera, edgeNeighbours, cornerNeighbours, corners, around });
    }
  return slots;
}

/** Grid distance between slots: Chebyshev for 8-neighbourhood, Manhattan for 4 (ring number during recovery). */
export function ringDistance(a: Slot, b: Slot, neighbourhood: 4 | 8): number {
  const dr = Math.abs(a.row - b.row), dc = Math.abs(a.col - b.col);
  return neighbourhood === 8 ? Math.max(dr, dc) : dr + dc;
}

/** A registered pose from the state file or a message: R a 3x3 row-major rotation, t in metres; throws naming the field. */
function validatePose(pose: Pose3, name: string): Pose3 {
  if (!pose || !Array.isArray(pose.R) || pose.R.length !== 9 || !pose.R.every(Number.isFinite))
    throw new Error(`${name}.R must be 9 finite numbers (3x3 row-major rotation)`);
  if (!Array.isArray(pose.t) || pose.t.length !== 3 || !pose.t.every(Number.isFinite))
    throw new Error(`${name}.t must be 3 finite numbers (metres)`);
  const R = pose.R;
  for (let i = 0; i < 3; i++)
    for (let j = 0; j < 3; j++) {
      const dot = R[i * 3] * R[j * 3] + R[i * 3 + 1] * R[j * 3 + 1] + R[i * 3 + 2] * R[j * 3 + 2];
      if (Math.abs(dot - (i === j ? 1 : 0)) > 1e-6) throw new Error(`${name}.R must be orthonormal (R·Rᵀ = I)`);
    }
  return pose;
}
