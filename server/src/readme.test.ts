import { readFileSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { ERROR_CODES } from '@roundel/protocol';
import { DEFAULTS, FLAGS } from './options.ts';
import { FILES } from './persisted.ts';

const readme = readFileSync(new URL('../README.md', import.meta.url), 'utf8');

describe('server/README.md', () => {
  it('lists every error code of the protocol', () => {
    for (const code of ERROR_CODES) expect(readme, code).toContain(`| \`${code}\``);
  });

  it('lists every flag with its environment variable', () => {
    for (const f of FLAGS) {
      expect(readme, f.flag).toContain(`\`${f.flag}`);
      if (f.env) expect(readme, f.env).toContain(`\`${f.env}`);
    }
  });

  it('states the defaults the code uses', () => {
    expect(readme).toContain(`| \`${DEFAULTS.port}\``);
    expect(readme).toContain(`\`${DEFAULTS.maxMessageBytes}\``);
    expect(readme).toContain(`| \`${DEFAULTS.cameraRatePerS}\``);
    expect(readme).toContain(`| \`${DEFAULTS.consumerRatePerS}\``);
    for (const file of Object.values(FILES)) expect(readme, file).toContain(`| \`${file}\``);
  });
});
