import { describe, expect, it } from 'vitest';
import { SlotTable } from './slots.ts';

const grid = { rows: 2, cols: 2, spacingM: [1.5, 1] as [number, number] };

describe('SlotTable', () => {
  it('hands out free slots in row-major order and returns a reconnecting device to its slot', () => {
    const t = new SlotTable(grid);
    expect(t.join('a', undefined)).toMatchObject({ ok: true, slot: 'r0c0' });
    expect(t.join('b', undefined)).toMatchObject({ ok: true, slot: 'r0c1' });
    t.leave('a');
    expect(t.join('c', undefined)).toMatchObject({ ok: true, slot: 'r1c0' });
    expect(t.join('a', undefined)).toMatchObject({ ok: true, slot: 'r0c0', previous: 'r0c0' });
  });

  it('slotTaken while the holder is connected, unless forced; free once it left', () => {
    const t = new SlotTable(grid);
    t.join('a', 'r1c1');
    expect(t.join('b', 'r1c1')).toMatchObject({ ok: false, code: 'slotTaken' });
    expect(t.join('b', 'r1c1', true)).toMatchObject({ ok: true, slot: 'r1c1' });
    expect(t.slotOf('a')).toBeNull();
    t.leave('b');
    expect(t.join('a', 'r1c1')).toMatchObject({ ok: true });
    expect(t.join('x', 'r5c5')).toMatchObject({ ok: false, code: 'unknownSlot' });
  });

  it('noFreeSlot when every slot is held by a connected device; an offline owner yields its slot', () => {
    const t = new SlotTable({ rows: 1, cols: 1, spacingM: [1, 1] });
    t.join('a', undefined);
    expect(t.join('b', undefined)).toMatchObject({ ok: false, code: 'noFreeSlot' });
    t.leave('a');
    expect(t.join('b', undefined)).toMatchObject({ ok: true, slot: 'r0c0' });
    expect(t.slotOf('a')).toBeNull();
  });

  it('move swaps with the device already in the target slot', () => {
    const t = new SlotTable(grid);
    t.join('a', 'r0c0');
    t.join('b', 'r0c1');
    expect(t.move('a', 'r0c1')).toEqual({
      ok: true,
      moved: [
        { deviceId: 'a', slot: 'r0c1' },
        { deviceId: 'b', slot: 'r0c0' },
      ],
    });
    expect(t.move('zzz', 'r0c0')).toMatchObject({ ok: false, code: 'unknownCamera' });
  });

  it('restores saved assignments and drops the ones outside a new grid', () => {
    const t = new SlotTable(grid, { a: 'r1c1', b: 'r9c9' });
    expect(t.toJSON()).toEqual({ a: 'r1c1' });
    expect(t.setGrid({ rows: 1, cols: 2, spacingM: [1, 1] })).toEqual(['a']);
    expect(t.toJSON()).toEqual({});
  });
});
