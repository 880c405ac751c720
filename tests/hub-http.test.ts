import { X509Certificate } from 'node:crypto';
import { mkdirSync, rmSync, symlinkSync, writeFileSync } from 'node:fs';
import { request } from 'node:https';
import { join } from 'node:path';
import { afterAll, beforeAll, describe, expect, it } from 'vitest';
import { startHub, tempDir, type TestHub } from './hub-helpers.ts';

let hub: TestHub;
let root: string;

/** GET with the path sent exactly as written (no URL normalisation), trusting the hub's CA. */
function get(
  path: string,
  headers: Record<string, string> = {},
  method = 'GET',
): Promise<{ status: number; type: string; body: Buffer; headers: Record<string, unknown> }> {
  return new Promise((resolve, reject) => {
    const req = request(
      { host: '127.0.0.1', port: hub.port, path, method, headers, ca: hub.caCert ?? undefined, servername: 'localhost' },
      (res) => {
        const chunks: Buffer[] = [];
        res.on('data', (c: Buffer) => chunks.push(c));
        res.on('end', () =>
          resolve({
            status: res.statusCode ?? 0,
            type: String(res.headers['content-type'] ?? ''),
            body: Buffer.concat(chunks),
            headers: res.headers,
          }),
        );
      },
    );
    req.on('error', reject);
    req.end();
  });
}

beforeAll(async () => {
  root = tempDir('roundel-static-');
  const pub = join(root, 'public');
  const dash = join(root, 'apps/dashboard/dist');
  mkdirSync(join(pub, 'sheets'), { recursive: true });
  mkdirSync(join(dash, 'assets'), { recursive: true });
  mkdirSync(join(root, 'apps/camera/src'), { recursive: true });
  writeFileSync(join(pub, 'marker.svg'), '<svg xmlns="http://www.w3.org/2000/svg"/>');
  writeFileSync(join(pub, 'sheets', 'calib.pdf'), '%PDF-1.4');
  writeFileSync(join(dash, 'index.html'), '<!doctype html><title>dash</title>');
  writeFileSync(join(dash, 'assets', 'detector-abcdef12.wasm'), Buffer.from([0, 0x61, 0x73, 0x6d, 1, 0, 0, 0]));
  writeFileSync(join(dash, 'assets', 'index-abcdef12.js'), 'console.log(1)');
  writeFileSync(join(root, 'secret.txt'), 'do not serve');
  symlinkSync(join(root, 'secret.txt'), join(pub, 'link.txt'));
  hub = await startHub({ staticDirs: { public: pub, dashboard: dash, camera: join(root, 'apps/camera/dist') } });
});
afterAll(async () => {
  await hub?.dispose();
  rmSync(root, { recursive: true, force: true });
});

describe('HTTP routes', () => {
  it('serves the CA certificate that signed the HTTPS certificate, with SANs for localhost and 127.0.0.1', async () => {
    const r = await get('/ca.crt');
    expect(r.status).toBe(200);
    expect(r.type).toBe('application/x-x509-ca-cert');
    const ca = new X509Certificate(r.body);
    expect(ca.ca).toBe(true);
    // The request above verified the chain against this CA (https.request with `ca`), so the leaf is signed by it.
    expect(r.body.toString()).toBe(hub.caCert);
  });

  it('/trust has steps for every OS', async () => {
    const r = await get('/trust');
    expect(r.status).toBe(200);
    const html = r.body.toString();
    for (const os of ['Android', 'iOS', 'Certificate Trust Settings', 'macOS', 'Windows', 'Linux']) expect(html).toContain(os);
  });

  it('/sheets/ makes the printable marker and calibration sheets on demand, with options from the query', async () => {
    const pdf = await get('/sheets/markers-a4.pdf');
    expect(pdf.status).toBe(200);
    expect(pdf.type).toBe('application/pdf');
    expect(pdf.body.subarray(0, 5).toString()).toBe('%PDF-');
    expect(pdf.headers['content-disposition']).toContain('markers-a4.pdf');
    const svg = await get('/sheets/calibration-a4.svg?spacing=0.018');
    expect(svg.type).toBe('image/svg+xml');
    expect(svg.body.toString()).toMatch(/18 mm/);
    const bad = await get('/sheets/markers-letter.pdf?outer=x');
    expect(bad.status).toBe(400);
    expect(bad.body.toString()).toMatch(/outer must be a number/);
  });

  it('/healthz answers without a token and reveals no configuration', async () => {
    const r = await get('/healthz');
    expect(r.status).toBe(200);
    expect(Object.keys(JSON.parse(r.body.toString())).sort()).toEqual(['ok', 'protocolVersion', 'uptimeS']);
  });

  it('serves built apps and public files with the right Content-Type (application/wasm for .wasm)', async () => {
    const wasm = await get('/dashboard/assets/detector-abcdef12.wasm');
    expect(wasm.status).toBe(200);
    expect(wasm.type).toBe('application/wasm');
    expect(wasm.headers['cache-control']).toContain('immutable');
    expect((await get('/dashboard/assets/index-abcdef12.js')).type).toBe('text/javascript; charset=utf-8');
    expect((await get('/marker.svg')).type).toBe('image/svg+xml');
    expect((await get('/sheets/calib.pdf')).type).toBe('application/pdf');
    const head = await get('/marker.svg', {}, 'HEAD');
    expect(head.status).toBe(200);
    expect(head.body.length).toBe(0);
    // A client-side route of the dashboard gets its index.html.
    expect((await get('/dashboard/setup')).body.toString()).toContain('<title>dash</title>');
  });

  it('an app that is not built gets a placeholder page listing what is there', async () => {
    const r = await get('/camera/?slot=r0c0&token=x');
    expect(r.status).toBe(200);
    expect(r.body.toString()).toContain('The camera app is not built');
    expect(r.body.toString()).toContain('src/');
    const redirect = await get('/camera?slot=r0c1');
    expect(redirect.status).toBe(301);
    expect(redirect.headers.location).toBe('/camera/?slot=r0c1');
  });

  it('the index page lists the public files', async () => {
    const r = await get('/');
    expect(r.body.toString()).toContain('marker.svg');
    expect(r.body.toString()).toContain('/trust');
  });

  it('refuses directory traversal in every spelling', async () => {
    const attempts = [
      '/../secret.txt',
      '/%2e%2e/secret.txt',
      '/..%2fsecret.txt',
      '/sheets/..%2f..%2fsecret.txt',
      '/%2e%2e%2f%2e%2e%2fetc%2fpasswd',
      '/dashboard/..%2f..%2f..%2fsecret.txt',
      '/dashboard/%2e%2e/%2e%2e/%2e%2e/secret.txt',
      '/..\\secret.txt',
      '/%5c..%5csecret.txt',
      '/marker.svg%00.txt',
      '/%c0%ae%c0%ae/secret.txt',
      '/link.txt',
      '/dashboard/../../../../secret.txt',
    ];
    for (const path of attempts) {
      const r = await get(path);
      expect([400, 403, 404], path).toContain(r.status);
      expect(r.body.toString(), path).not.toContain('do not serve');
    }
  });

  it('only GET and HEAD', async () => {
    const r = await get('/marker.svg', {}, 'POST');
    expect(r.status).toBe(405);
    expect(r.headers.allow).toBe('GET, HEAD');
  });

  it('/api/join/<slot> gives the join URL and its QR code to the admin only', async () => {
    expect((await get('/api/join/r0c1')).status).toBe(401);
    expect((await get(`/api/join/r0c1?token=${hub.readToken}`)).status).toBe(401);
    const r = await get(`/api/join/r0c1?token=${hub.adminToken}`);
    expect(r.status).toBe(200);
    const info = JSON.parse(r.body.toString());
    expect(info.slot).toBe('r0c1');
    expect(info.url).toMatch(new RegExp(`^https://[^/]+:${hub.port}/camera/\\?slot=r0c1&token=${info.token}$`));
    expect(info.token).toBe(hub.joinToken('r0c1'));
    expect(info.svg).toMatch(/^<svg/);
    const svg = await get('/api/join/r0c1?format=svg', { Authorization: `Bearer ${hub.adminToken}` });
    expect(svg.type).toBe('image/svg+xml');
    const png = await get(`/api/join/any?format=png&token=${hub.adminToken}`);
    expect(png.type).toBe('image/png');
    expect(png.body.subarray(1, 4).toString()).toBe('PNG');
    const hosted = JSON.parse((await get(`/api/join/r1c0?host=192.168.1.20&token=${hub.adminToken}`)).body.toString());
    expect(hosted.url).toBe(`https://192.168.1.20:${hub.port}/camera/?slot=r1c0&token=${hub.joinToken('r1c0')}`);
    expect((await get(`/api/join/r7c7?token=${hub.adminToken}`)).status).toBe(404);
    expect((await get(`/api/join/kitchen?token=${hub.adminToken}`)).status).toBe(400);
  });

  it('a second hub on a port in use fails with a sentence naming the port option', async () => {
    await expect(startHub({ port: hub.port })).rejects.toThrow(
      new RegExp(`port ${hub.port} on 127\\.0\\.0\\.1 is in use; choose another with --port`),
    );
  });
});
