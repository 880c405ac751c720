import { X509Certificate } from 'node:crypto';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { ensureCertificates, loadUserCertificate } from './certs.ts';
import { createLogger } from './log.ts';

const dir = mkdtempSync(join(tmpdir(), 'roundel-certs-'));
afterAll(() => rmSync(dir, { recursive: true, force: true }));
const log = createLogger('silent');

describe('certificates', () => {
  it('makes a CA and a server certificate it signed, valid for localhost, 127.0.0.1 and the LAN IPs', async () => {
    const m = await ensureCertificates(dir, ['192.168.1.7'], log);
    const ca = new X509Certificate(m.caCert as string);
    const leaf = new X509Certificate(m.cert);
    expect(ca.ca).toBe(true);
    expect(leaf.ca).toBe(false);
    expect(leaf.verify(ca.publicKey)).toBe(true);
    expect(leaf.checkIssued(ca)).toBe(true);
    expect(leaf.subjectAltName).toContain('DNS:localhost');
    expect(leaf.subjectAltName).toContain('IP Address:127.0.0.1');
    expect(leaf.subjectAltName).toContain('IP Address:192.168.1.7');
    expect(leaf.checkIP('192.168.1.7')).toBe('192.168.1.7');
    // Apple's limit for TLS server certificates.
    expect((Date.parse(leaf.validTo) - Date.parse(leaf.validFrom)) / 86_400_000).toBeLessThanOrEqual(398);
  });

  it('keeps both on restart, and remakes only the leaf when the LAN addresses change', async () => {
    const first = { ca: readFileSync(join(dir, 'certs/ca.crt'), 'utf8'), leaf: readFileSync(join(dir, 'certs/server.crt'), 'utf8') };
    const same = await ensureCertificates(dir, ['192.168.1.7'], log);
    expect(same.cert).toBe(first.leaf);
    expect(same.caCert).toBe(first.ca);
    const moved = await ensureCertificates(dir, ['10.0.0.5'], log);
    expect(moved.caCert).toBe(first.ca);
    expect(moved.cert).not.toBe(first.leaf);
    expect(new X509Certificate(moved.cert).checkIP('10.0.0.5')).toBe('10.0.0.5');
    expect(new X509Certificate(moved.cert).verify(new X509Certificate(first.ca).publicKey)).toBe(true);
  });

  it('user certificates: a clear error naming the option when a file is missing or not PEM', () => {
    expect(() => loadUserCertificate(join(dir, 'nope.pem'), join(dir, 'certs/server.key'))).toThrow(
      /--cert .*nope\.pem: cannot read the certificate/,
    );
    writeFileSync(join(dir, 'bad.pem'), 'hello');
    expect(() => loadUserCertificate(join(dir, 'bad.pem'), join(dir, 'certs/server.key'))).toThrow(
      /--cert .*bad\.pem: not a PEM certificate/,
    );
    const ok = loadUserCertificate(join(dir, 'certs/server.crt'), join(dir, 'certs/server.key'));
    expect(ok.caCert).toBeNull();
  });
});
