import { describe, expect, it } from 'vitest';
import { FLAGS, helpText, parseCli, resolveHubOptions } from './options.ts';

describe('parseCli', () => {
  it('reads flags in both spellings and maps them to createHub options', () => {
    const cli = parseCli(['--port', '9000', '--host=127.0.0.1', '--data', '/tmp/x', '--no-qr', '--log-level', 'debug'], {});
    expect(cli.hub).toMatchObject({ port: 9000, host: '127.0.0.1', dataDir: '/tmp/x', logLevel: 'debug' });
    expect(cli.qr).toBe(false);
  });

  it('takes every option from its environment variable, and a flag wins over the variable', () => {
    const env = {
      ROUNDEL_PORT: '7000',
      ROUNDEL_DATA: '/srv/roundel',
      ROUNDEL_ADMIN_TOKEN: 'a'.repeat(20),
      ROUNDEL_READ_TOKEN: 'r'.repeat(20),
      ROUNDEL_NO_QR: '1',
      ROUNDEL_CAMERA_RATE: '60',
    };
    const cli = parseCli([], env);
    expect(cli.hub).toMatchObject({
      port: 7000,
      dataDir: '/srv/roundel',
      adminToken: 'a'.repeat(20),
      readToken: 'r'.repeat(20),
      cameraRatePerS: 60,
    });
    expect(cli.qr).toBe(false);
    expect(parseCli(['--port', '7001'], env).hub.port).toBe(7001);
    for (const f of FLAGS) if (f.key !== 'help') expect(f.env, f.flag).toMatch(/^ROUNDEL_[A-Z_]+$/);
  });

  it('a wrong option fails with a sentence naming it and the allowed range', () => {
    expect(() => parseCli(['--port', '70000'], {})).toThrow(/--port \(ROUNDEL_PORT\) must be an integer from 0 to 65535, got 70000/);
    expect(() => parseCli(['--port', 'abc'], {})).toThrow(/--port must be an integer, got "abc"/);
    expect(() => parseCli([], { ROUNDEL_PORT: '-1' })).toThrow(/--port \(ROUNDEL_PORT\) must be an integer from 0 to 65535/);
    expect(() => parseCli(['--log-level', 'loud'], {})).toThrow(
      /--log-level \(ROUNDEL_LOG_LEVEL\) must be one of silent, error, warn, info, debug/,
    );
    expect(() => parseCli(['--admin-token', 'short'], {})).toThrow(/--admin-token \(ROUNDEL_ADMIN_TOKEN\) must be 16–256 characters/);
    expect(() => parseCli(['--cert', 'a.pem'], {})).toThrow(/--cert and --key must be given together/);
    expect(() => parseCli(['--frobnicate'], {})).toThrow(/unknown option "--frobnicate"; the options are --port/);
    expect(() => parseCli(['--port'], {})).toThrow(/--port needs a value/);
    expect(() => parseCli(['--no-qr=1'], {})).toThrow(/--no-qr takes no value/);
  });

  it('help lists every flag with its environment variable', () => {
    const h = helpText();
    for (const f of FLAGS) {
      expect(h).toContain(f.flag);
      if (f.env) expect(h).toContain(f.env);
    }
  });
});

describe('resolveHubOptions', () => {
  it('fills the documented defaults', () => {
    const o = resolveHubOptions({});
    expect(o).toMatchObject({
      port: 8443,
      host: '0.0.0.0',
      tls: true,
      maxMessageBytes: 262144,
      cameraRatePerS: 120,
      consumerRatePerS: 20,
      helloTimeoutMs: 5000,
    });
    expect(o.dataDir).toBe(`${process.cwd()}/.data`);
    expect(o.staticDirs.camera).toMatch(/apps\/camera\/dist$/);
  });

  it('rejects out-of-range programmatic options by name', () => {
    expect(() => resolveHubOptions({ maxMessageBytes: 10 })).toThrow(/maxMessageBytes must be an integer from 1024/);
    expect(() => resolveHubOptions({ helloTimeoutMs: 1.5 })).toThrow(/helloTimeoutMs must be an integer/);
    expect(() => resolveHubOptions({ tls: 'yes' as unknown as boolean })).toThrow(/tls must be true or false/);
  });
});
