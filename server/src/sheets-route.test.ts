import { describe, expect, test } from 'vitest';
import { sheetNames, sheetResponse } from './sheets-route.ts';

const q = (s = '') => new URLSearchParams(s);

describe('/sheets/ route', () => {
  test('every listed sheet is generated, PDF or exact-size SVG', () => {
    for (const name of sheetNames) {
      const r = sheetResponse(`/sheets/${name}`, q());
      expect(r?.status, name).toBe(200);
      if (name.endsWith('.pdf')) expect(new TextDecoder().decode((r!.body as Uint8Array).slice(0, 5))).toBe('%PDF-');
      else expect(String(r!.body)).toMatch(/<svg[^>]+width="(210|215\.9)mm"/);
    }
  });

  test('marker diameters from the query reach the drawing', () => {
    const r = sheetResponse('/sheets/markers-a4.svg', q('outer=0.08&inner=0.033'));
    expect(r?.status).toBe(200);
    expect(String(r!.body)).toMatch(/80 mm/);
  });

  test('bad options are a 400 naming the query parameter', () => {
    expect(sheetResponse('/sheets/markers-a4.pdf', q('outer=abc'))).toMatchObject({
      status: 400,
      body: expect.stringMatching(/^outer must be a number/),
    });
    expect(sheetResponse('/sheets/markers-a4.pdf', q('outer=2'))).toMatchObject({ status: 400, body: expect.stringMatching(/^outer:/) });
    expect(sheetResponse('/sheets/calibration-a4.svg', q('page=3'))).toMatchObject({
      status: 400,
      body: expect.stringMatching(/page must be/),
    });
  });

  test('a calibration grid that does not fit the paper says which spacing would', () => {
    expect(sheetResponse('/sheets/calibration-letter.pdf', q())).toMatchObject({
      status: 400,
      body: expect.stringMatching(/^spacing: .*at most 18\.9 mm/),
    });
    expect(sheetResponse('/sheets/calibration-letter.pdf', q('spacing=0.018'))?.status).toBe(200);
  });

  test('other paths are not sheets', () => {
    expect(sheetResponse('/sheets/markers-a3.pdf', q())).toBeNull();
    expect(sheetResponse('/sheets/../x', q())).toBeNull();
  });
});
