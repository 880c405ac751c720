export * from './version.ts';
export * from './error-codes.ts';
export * from './values.ts';
export * from './messages.ts';
export * from './parse.ts';
export * from './rosbridge.ts';
export * from './json-schemas.ts';
export * from './plausibility.ts';
