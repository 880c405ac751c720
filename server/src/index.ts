export { createHub, type CreateHubOptions, type Hub, type HubStats } from './hub/hub.ts';
export { resolveHubOptions, parseCli, helpText, DEFAULTS, FLAGS, type HubOptions, type CliOptions } from './options.ts';
export { createLogger, type Logger, type LogLevel } from './log.ts';
export { joinToken, tokenEquals } from './tokens.ts';
export { createCoordinator, type CoordinatorPort, type CoordOutput, type CoordinatorInit } from './coord/port.ts';
