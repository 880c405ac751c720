// The hub's first page as a new user opens it: three steps (print, calibrate, place phones), the printable sheets at the
// marker diameters and ID code the hub is set to (coded markers included), the calibration sheet, trust page, dashboard.
import { request } from 'node:https';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { connectDashboard, startHub, type TestHub } from './hub-helpers.ts';

let hub: TestHub;

function get(path: string): Promise<{ status: number; type: string; body: Buffer }> {
  return new Promise((resolve, reject) => {
    const req = request({ host: '127.0.0.1', port: hub.port, path, ca: hub.caCert ?? undefined, servername: 'localhost' }, (res) => {
      const chunks: Buffer[] = [];
      res.on('data', (c: Buffer) => chunks.push(c));
      res.on('end', () =>
        resolve({ status: res.statusCode ?? 0, type: String(res.headers['content-type'] ?? ''), body: Buffer.concat(chunks) }),
      );
    });
    req.on('error', reject);
    req.end();
  });
}

beforeAll(async () => {
  hub = await startHub();
  // The lab uses 100 mm rings with a 40 mm disc and a 10-bit ID code.
  const d = await connectDashboard(hub);
  await d.next('config');
  d.send({ type: 'setSettings', requestId: 's', detector: { outerDiameterM: 0.1, innerDiameterM: 0.04, idBits: 10, idMinHamming: 2 } });
  await d.next((m) => m.type === 'ack' && m.requestId === 's');
  d.close();
});
afterAll(async () => {
  await hub?.dispose();
});

describe('the hub home page', () => {
  it("says print, calibrate, place phones and links every sheet at the hub's settings, the trust page and the dashboard", async () => {
    const r = await get('/');
    expect(r.status).toBe(200);
    const html = r.body.toString();
    const text = html.replace(/<[^>]+>/g, ' ').replace(/\s+/g, ' ');
    expect(text).toMatch(/Print\. .*Calibrate each phone\. .*Place the phones\./);
    expect(text).toContain('outer 100 mm / inner 40 mm');
    const hrefs = [...html.matchAll(/href="([^"]+)"/g)].map((m) => m[1].replace(/&amp;/g, '&'));
    expect(hrefs).toEqual(
      expect.arrayContaining([
        '/sheets/markers-a4.pdf?outer=0.1&inner=0.04',
        '/sheets/markers-letter.pdf?outer=0.1&inner=0.04',
        '/sheets/ids-a4.pdf?outer=0.1&inner=0.04&bits=10&hamming=2',
        '/sheets/ids-letter.pdf?outer=0.1&inner=0.04&bits=10&hamming=2',
        '/sheets/calibration-a4.pdf',
        '/sheets/calibration-letter.pdf?spacing=0.018',
        '/trust',
        '/dashboard/',
        '/camera/',
        '/ca.crt',
      ]),
    );
    // Every link works: sheets are PDFs, pages answer.
    for (const h of hrefs) {
      const res = await get(h);
      expect(res.status, h).toBe(200);
      if (h.startsWith('/sheets/')) expect(res.body.subarray(0, 5).toString(), h).toBe('%PDF-');
    }
  });

  it("serves the sheets at the hub's diameters and ID code when a link carries none (the dashboard's and camera page's links)", async () => {
    const markers = (await get('/sheets/markers-a4.svg')).body.toString();
    expect(markers).toMatch(/outer 100 mm \/ inner 40 mm/);
    const coded = (await get('/sheets/ids-a4.svg')).body.toString();
    expect(coded).toMatch(/100 mm/);
    expect(coded).toMatch(/10[- ]bit|bits 10|10 bits/);
    expect((await get('/sheets/markers-a4.svg?outer=0.08&inner=0.033')).body.toString()).toMatch(/outer 80 mm \/ inner 33 mm/);
    const bad = await get('/sheets/ids-a4.pdf?bits=40');
    expect(bad.status).toBe(400);
    expect(bad.body.toString()).toMatch(/^bits: expected an integer in 3\.\.16, got 40/);
  });
});
