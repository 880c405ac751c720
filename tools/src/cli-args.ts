// Option values shared by the command-line tools: each throws an Error naming the option and what it got.
import type { PaperName } from '@roundel/sheets';

/** A finite number given after `name`. */
export function numberArg(name: string, v: string | undefined): number {
  const x = Number(v);
  if (v === undefined || v.trim() === '' || !Number.isFinite(x))
    throw new Error(`${name}: expected a number, got ${v === undefined ? 'nothing' : JSON.stringify(v)}`);
  return x;
}

/** `--paper a4|letter`. */
export function paperArg(v: string | undefined): PaperName {
  if (v !== 'a4' && v !== 'letter') throw new Error(`--paper: expected a4 or letter, got ${JSON.stringify(v ?? '')}`);
  return v;
}
