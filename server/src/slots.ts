import { gridSlotIds, type GridConfig } from '@roundel/protocol';

export type JoinResult =
  { ok: true; slot: string; previous: string | null } | { ok: false; code: 'slotTaken' | 'noFreeSlot' | 'unknownSlot'; message: string };

/**
 * Which device owns which slot. Assignments (deviceId → slot) are persistent and survive disconnects, so a
 * camera that reconnects gets its slot back; `live` holds the devices connected right now.
 */
export class SlotTable {
  private slots: string[];
  /** deviceId → slot, persisted. */
  readonly assignments = new Map<string, string>();
  /** deviceIds connected now. */
  private readonly live = new Set<string>();

  constructor(
    private grid: GridConfig,
    saved: Record<string, string> = {},
  ) {
    this.slots = gridSlotIds(grid);
    for (const [device, slot] of Object.entries(saved)) {
      if (this.slots.includes(slot) && !this.ownerOf(slot)) this.assignments.set(device, slot);
    }
  }

  get slotIds(): readonly string[] {
    return this.slots;
  }

  has(slot: string): boolean {
    return this.slots.includes(slot);
  }

  ownerOf(slot: string): string | null {
    for (const [d, s] of this.assignments) if (s === slot) return d;
    return null;
  }

  slotOf(deviceId: string): string | null {
    return this.assignments.get(deviceId) ?? null;
  }

  isLive(deviceId: string): boolean {
    return this.live.has(deviceId);
  }

  /**
   * Assigns a slot to a connecting camera: the requested one (slotTaken if another connected device holds it,
   * unless `force`), else its previous one, else the first slot nobody owns, else the first slot whose owner is offline.
   */
  join(deviceId: string, requested: string | undefined, force = false): JoinResult {
    const previous = this.assignments.get(deviceId) ?? null;
    let slot: string | undefined;
    if (requested !== undefined) {
      if (!this.has(requested))
        return { ok: false, code: 'unknownSlot', message: `slot ${requested} is not in the ${this.grid.rows}×${this.grid.cols} grid` };
      const owner = this.ownerOf(requested);
      if (owner !== null && owner !== deviceId && this.live.has(owner) && !force) {
        return { ok: false, code: 'slotTaken', message: `slot ${requested} is held by connected camera ${owner}` };
      }
      slot = requested;
    } else if (previous !== null) {
      slot = previous;
    } else {
      slot = this.slots.find((s) => this.ownerOf(s) === null) ?? this.slots.find((s) => !this.live.has(this.ownerOf(s) as string));
      if (slot === undefined)
        return { ok: false, code: 'noFreeSlot', message: `all ${this.slots.length} slots are held by connected cameras` };
    }
    const owner = this.ownerOf(slot);
    if (owner !== null && owner !== deviceId) this.assignments.delete(owner);
    this.assignments.set(deviceId, slot);
    this.live.add(deviceId);
    return { ok: true, slot, previous };
  }

  leave(deviceId: string): void {
    this.live.delete(deviceId);
  }

  /** Moves a device to `slot`; a device already there takes the mover's old slot (or none). Returns who moved where. */
  move(
    deviceId: string,
    slot: string,
  ):
    | { ok: true; moved: { deviceId: string; slot: string | null }[] }
    | { ok: false; code: 'unknownSlot' | 'unknownCamera'; message: string } {
    if (!this.has(slot))
      return { ok: false, code: 'unknownSlot', message: `slot ${slot} is not in the ${this.grid.rows}×${this.grid.cols} grid` };
    if (!this.assignments.has(deviceId) && !this.live.has(deviceId))
      return { ok: false, code: 'unknownCamera', message: `no camera with deviceId ${deviceId} is known` };
    const old = this.assignments.get(deviceId) ?? null;
    const other = this.ownerOf(slot);
    const moved: { deviceId: string; slot: string | null }[] = [];
    if (other !== null && other !== deviceId) {
      if (old !== null) this.assignments.set(other, old);
      else this.assignments.delete(other);
      moved.push({ deviceId: other, slot: old });
    }
    this.assignments.set(deviceId, slot);
    moved.unshift({ deviceId, slot });
    return { ok: true, moved };
  }

  /** Changes the grid; assignments to slots that no longer exist are dropped (those devices get a new slot when they next join). */
  setGrid(grid: GridConfig): string[] {
    this.grid = grid;
    this.slots = gridSlotIds(grid);
    const dropped: string[] = [];
    for (const [d, s] of this.assignments)
      if (!this.slots.includes(s)) {
        this.assignments.delete(d);
        dropped.push(d);
      }
    return dropped;
  }

  toJSON(): Record<string, string> {
    return Object.fromEntries(this.assignments);
  }
}
