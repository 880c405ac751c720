import { X509Certificate } from 'node:crypto';
import { existsSync, mkdirSync, readFileSync } from 'node:fs';
import { join } from 'node:path';
import selfsigned from 'selfsigned';
import type { Logger } from './log.ts';
import { writeFileAtomic } from './store.ts';

export interface TlsMaterial {
  key: string;
  cert: string;
  /** PEM of the local CA that signed `cert`; null when the user supplied their own certificate. */
  caCert: string | null;
  /** Names and addresses the server certificate is valid for. */
  altNames: string[];
}

const DAY_MS = 86_400_000;
const CA_DAYS = 3650;
/** Apple platforms refuse TLS server certificates valid for more than 398 days. */
const LEAF_DAYS = 397;

/** DNS names and IPs the server certificate must cover. */
export function wantedAltNames(lanIps: string[]): string[] {
  return [...new Set(['localhost', '127.0.0.1', '::1', ...lanIps])];
}

function certAltNames(pem: string): string[] {
  const san = new X509Certificate(pem).subjectAltName ?? '';
  return san
    .split(', ')
    .map((s) => s.replace(/^(DNS:|IP Address:)/, ''))
    .filter(Boolean)
    .map((s) => (s === '0:0:0:0:0:0:0:1' ? '::1' : s));
}

function isIp(s: string): boolean {
  return /^\d+\.\d+\.\d+\.\d+$/.test(s) || s.includes(':');
}

/**
 * Loads or makes `certs/ca.{crt,key}` and `certs/server.{crt,key}` in the data directory. The CA is kept for 10 years;
 * the server certificate is made again when the LAN addresses change or it expires within 30 days.
 */
export async function ensureCertificates(dataDir: string, lanIps: string[], log: Logger, nowMs = Date.now()): Promise<TlsMaterial> {
  const dir = join(dataDir, 'certs');
  mkdirSync(dir, { recursive: true, mode: 0o700 });
  const caCrtPath = join(dir, 'ca.crt');
  const caKeyPath = join(dir, 'ca.key');
  const crtPath = join(dir, 'server.crt');
  const keyPath = join(dir, 'server.key');

  let caCert: string | null = null;
  let caKey: string | null = null;
  if (existsSync(caCrtPath) && existsSync(caKeyPath)) {
    try {
      caCert = readFileSync(caCrtPath, 'utf8');
      caKey = readFileSync(caKeyPath, 'utf8');
      const x = new X509Certificate(caCert);
      if (!x.ca || Date.parse(x.validTo) < nowMs + 30 * DAY_MS) throw new Error('not a CA or about to expire');
    } catch (err) {
      log.warn(`local CA in ${dir} unusable (${(err as Error).message}); making a new one — phones must trust it again`);
      caCert = caKey = null;
    }
  }
  let newCa = false;
  if (!caCert || !caKey) {
    const ca = await selfsigned.generate(
      [
        { name: 'commonName', value: 'Roundel local CA' },
        { name: 'organizationName', value: 'Roundel' },
      ],
      {
        keyType: 'ec',
        curve: 'P-256',
        algorithm: 'sha256',
        notBeforeDate: new Date(nowMs - DAY_MS),
        notAfterDate: new Date(nowMs + CA_DAYS * DAY_MS),
        extensions: [
          { name: 'basicConstraints', cA: true, pathLenConstraint: 0, critical: true },
          { name: 'keyUsage', keyCertSign: true, cRLSign: true, digitalSignature: true, critical: true },
        ],
      },
    );
    caCert = ca.cert;
    caKey = ca.private;
    writeFileAtomic(caKeyPath, caKey);
    writeFileAtomic(caCrtPath, caCert, 0o644);
    newCa = true;
    log.info(`made a local certificate authority in ${caCrtPath}`);
  }

  const wanted = wantedAltNames(lanIps);
  if (!newCa && existsSync(crtPath) && existsSync(keyPath)) {
    try {
      const cert = readFileSync(crtPath, 'utf8');
      const key = readFileSync(keyPath, 'utf8');
      const x = new X509Certificate(cert);
      const have = certAltNames(cert);
      const fresh = Date.parse(x.validTo) > nowMs + 30 * DAY_MS;
      const signedByCa = x.verify(new X509Certificate(caCert).publicKey);
      if (fresh && signedByCa && wanted.every((n) => have.includes(n))) return { key, cert, caCert, altNames: have };
      log.info('server certificate out of date (addresses changed or expiring); making a new one');
    } catch (err) {
      log.warn(`server certificate unusable (${(err as Error).message}); making a new one`);
    }
  }
  const leaf = await selfsigned.generate([{ name: 'commonName', value: 'Roundel hub' }], {
    keyType: 'ec',
    curve: 'P-256',
    algorithm: 'sha256',
    notBeforeDate: new Date(nowMs - DAY_MS),
    notAfterDate: new Date(nowMs + LEAF_DAYS * DAY_MS),
    ca: { key: caKey, cert: caCert },
    extensions: [
      { name: 'basicConstraints', cA: false, critical: true },
      { name: 'keyUsage', digitalSignature: true, keyEncipherment: true, critical: true },
      { name: 'extKeyUsage', serverAuth: true },
      { name: 'subjectAltName', altNames: wanted.map((n) => (isIp(n) ? { type: 7 as const, ip: n } : { type: 2 as const, value: n })) },
    ],
  });
  writeFileAtomic(keyPath, leaf.private);
  writeFileAtomic(crtPath, leaf.cert, 0o644);
  return { key: leaf.private, cert: leaf.cert, caCert, altNames: wanted };
}

/** Reads a user-supplied certificate and key, with a clear error naming the option when either cannot be read. */
export function loadUserCertificate(certFile: string, keyFile: string): TlsMaterial {
  let cert: string, key: string;
  try {
    cert = readFileSync(certFile, 'utf8');
  } catch (err) {
    throw new Error(`--cert ${certFile}: cannot read the certificate (${(err as Error).message})`);
  }
  try {
    key = readFileSync(keyFile, 'utf8');
  } catch (err) {
    throw new Error(`--key ${keyFile}: cannot read the private key (${(err as Error).message})`);
  }
  let altNames: string[] = [];
  try {
    altNames = certAltNames(cert);
  } catch (err) {
    throw new Error(`--cert ${certFile}: not a PEM certificate (${(err as Error).message})`);
  }
  return { key, cert, caCert: null, altNames };
}
