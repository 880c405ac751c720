/** Levelled logger writing one line per entry to stderr (or to a sink in tests). */
export type LogLevel = 'silent' | 'error' | 'warn' | 'info' | 'debug';
export const LOG_LEVELS: readonly LogLevel[] = ['silent', 'error', 'warn', 'info', 'debug'];

export interface Logger {
  error(msg: string): void;
  warn(msg: string): void;
  info(msg: string): void;
  debug(msg: string): void;
  readonly level: LogLevel;
}

export function createLogger(level: LogLevel = 'info', sink: (line: string) => void = (line) => process.stderr.write(line + '\n')): Logger {
  const rank = LOG_LEVELS.indexOf(level);
  const at = (l: LogLevel) => (msg: string) => {
    if (LOG_LEVELS.indexOf(l) <= rank) sink(`[roundel ${l}] ${msg}`);
  };
  return { error: at('error'), warn: at('warn'), info: at('info'), debug: at('debug'), level };
}
