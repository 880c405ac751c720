// eval:real's own logic: how detections are matched to annotated markers, and what a bad annotations file is told.
import { describe, expect, it } from 'vitest';
import type { Target } from '@roundel/detector';
import { matchDetections, parseAnnotations } from './eval-real.ts';
import { markdownTable } from './table.ts';

const at = (cx: number, cy: number) => ({ outer: { cx, cy, a: 10, b: 10, angle: 0 } }) as Target;

describe('eval:real', () => {
  it('matches a detection within half the annotated outer radius, nearest first, and counts the rest as false', () => {
    const markers = [
      { u: 100, v: 100, r_outer: 20 },
      { u: 200, v: 100, r_outer: 20 },
    ];
    // 9.9 px off the first (inside its 10 px gate), one 10.1 px off the second (outside), one far from both
    const { matched, falseIdx } = matchDetections(markers, [at(109.9, 100), at(210.1, 100), at(400, 400)]);
    expect(matched).toEqual([true, false]);
    expect(falseIdx).toEqual([1, 2]);
  });

  it('a second detection on an already matched marker (its disc, say) is neither a match nor false', () => {
    const { matched, falseIdx } = matchDetections([{ u: 50, v: 50, r_outer: 30 }], [at(51, 50), at(50, 52)]);
    expect(matched).toEqual([true]);
    expect(falseIdx).toEqual([]);
  });

  it('names what is wrong with an annotations file', () => {
    expect(() => parseAnnotations('{', 'a.json')).toThrow(/a\.json: not JSON/);
    expect(() => parseAnnotations('{"images": 3}', 'a.json')).toThrow(/an "images" array/);
    expect(() => parseAnnotations('{"images": [{"file": "x.png", "category": "c"}]}', 'a.json')).toThrow(
      /images\[0\] needs "file", "category" and "markers"/,
    );
    expect(() =>
      parseAnnotations('{"images": [{"file": "x.png", "category": "c", "markers": [{"u": 1, "v": 2, "r_outer": -1}]}]}', 'a.json'),
    ).toThrow(/images\[0\]\.markers\[0\] needs finite u, v and r_outer > 0/);
    expect(
      parseAnnotations('{"images": [{"file": "x.png", "category": "c", "markers": [{"u": 1, "v": 2, "r_outer": 3}]}]}', 'a.json')[0]
        .markers[0].r_outer,
    ).toBe(3);
  });

  it('prints a Markdown table with padded columns', () => {
    expect(
      markdownTable([
        ['a', 'bb'],
        [1, 'x'],
      ]),
    ).toBe('| a | bb |\n|---|----|\n| 1 | x  |');
  });
});
