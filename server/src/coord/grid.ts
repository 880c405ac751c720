// Grid of camera slots: each slot's pose in the world and which neighbour lies beyond each frame edge.
import { type GridConfig, parseSlotId, type Pose2, slotId } from '@roundel/protocol';
import { composePose, type Pose3 } from '@roundel/geometry';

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

/** Camera looking straight down, landscape: image u along world +x, image v along world −y, optical axis along −z (the thesis's arrangement). */
export const DOWNWARD_R: readonly number[] = Object.freeze([1, 0, 0, 0, -1, 0, 0, 0, -1]);

/** Pose2 in the floor plane as a Pose3 (rotation about z). */
export function pose2To3(p: Pose2): Pose3 {
  const c = Math.cos(p.theta),
    s = Math.sin(p.theta);
  return { R: [c, -s, 0, s, c, 0, 0, 0, 1], t: [p.tx, p.ty, 0] };
}

function checkNumber(name: string, v: unknown, min: number, max: number, integer = false): void {
  if (typeof v !== 'number' || !Number.isFinite(v) || v < min || v > max || (integer && !Number.isInteger(v)))
    throw new Error(`grid.${name} must be ${integer ? 'an integer' : 'a number'} in [${min}, ${max}], got ${JSON.stringify(v)}`);
}

/** Checks a grid (same rules as @roundel/protocol GridConfig) and throws an Error naming the bad field. */
export function validateGrid(grid: GridConfig): GridConfig {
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
    const p = parseSlotId(slot);
    if (!p || p.row >= grid.rows || p.col >= grid.cols)
      throw new Error(`grid.offsetsM key "${slot}" must be a slot inside ${grid.rows} × ${grid.cols} (like r0c1)`);
    if (!Array.isArray(off) || off.length !== 2 || !off.every(Number.isFinite))
      throw new Error(`grid.offsetsM.${slot} must be [x, y] in metres`);
  }
  if (grid.spacingM === undefined)
    for (let r = 0; r < grid.rows; r++)
      for (let c = 0; c < grid.cols; c++)
        if (!grid.offsetsM?.[slotId(r, c)]) throw new Error(`grid.offsetsM.${slotId(r, c)} is missing and grid.spacingM is not set`);
  return grid;
}

/**
 * Slots of a grid. `worldFromGrid` maps the origin camera's floor frame into the world (the world frame; identity by
 * default); `registered` gives explicit `world ← camera` poses that override the grid layout for those slots.
 */
export function buildSlots(grid: GridConfig, worldFromGrid?: Pose3, registered?: ReadonlyMap<string, Pose3>): Map<string, Slot> {
  validateGrid(grid);
  const [sx, sy] = grid.spacingM ?? [0, 0];
  const h = grid.cameraHeightM ?? DEFAULT_CAMERA_HEIGHT_M;
  const slots = new Map<string, Slot>();
  const inside = (r: number, c: number) => r >= 0 && c >= 0 && r < grid.rows && c < grid.cols;
  for (let r = 0; r < grid.rows; r++)
    for (let c = 0; c < grid.cols; c++) {
      const id = slotId(r, c);
      const given = grid.offsetsM?.[id];
      const offsetM: [number, number] = given ? [given[0], given[1]] : [c * sx, -r * sy];
      let worldFromCamera: Pose3 = { R: [...DOWNWARD_R], t: [offsetM[0], offsetM[1], h] };
      if (worldFromGrid) worldFromCamera = composePose(worldFromGrid, worldFromCamera);
      const reg = registered?.get(id);
      if (reg) worldFromCamera = validatePose(reg, `pose of ${id}`);
      const edgeNeighbours: Partial<Record<Edge, string>> = {};
      if (inside(r, c - 1)) edgeNeighbours.left = slotId(r, c - 1);
      if (inside(r, c + 1)) edgeNeighbours.right = slotId(r, c + 1);
      if (inside(r - 1, c)) edgeNeighbours.top = slotId(r - 1, c);
      if (inside(r + 1, c)) edgeNeighbours.bottom = slotId(r + 1, c);
      const cornerNeighbours: Record<string, string> = {};
      for (const [dr, v] of [
        [-1, 'top'],
        [1, 'bottom'],
      ] as const)
        for (const [dc, u] of [
          [-1, 'left'],
          [1, 'right'],
        ] as const)
          if (inside(r + dr, c + dc)) cornerNeighbours[`${v}+${u}`] = slotId(r + dr, c + dc);
      const corners = Object.entries(cornerNeighbours).map(([k, nb]) => {
        const [vertical, horizontal] = k.split('+') as [Edge, Edge];
        return { vertical, horizontal, slotId: nb };
      });
      const around: string[] = [];
      for (let dr = -1; dr <= 1; dr++) for (let dc = -1; dc <= 1; dc++) if (inside(r + dr, c + dc)) around.push(slotId(r + dr, c + dc));
      slots.set(id, { slotId: id, row: r, col: c, offsetM, worldFromCamera, edgeNeighbours, cornerNeighbours, corners, around });
    }
  return slots;
}

/** Grid distance between slots: Chebyshev for 8-neighbourhood, Manhattan for 4 (ring number during recovery). */
export function ringDistance(a: Slot, b: Slot, neighbourhood: 4 | 8): number {
  const dr = Math.abs(a.row - b.row),
    dc = Math.abs(a.col - b.col);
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
