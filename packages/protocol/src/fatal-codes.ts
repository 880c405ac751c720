// Which hub errors end a connection for good: a reconnect with the same hello cannot succeed.
import type { ErrorCode } from './error-codes.ts';
import type { Role } from './messages.ts';

/** Codes the hub refuses any role's `hello` with (then closes): a new token or a newer client or hub is needed. */
const REFUSED_HELLO: readonly ErrorCode[] = ['badToken', 'clientTooOld', 'serverTooOld', 'notAuthenticated', 'forbidden'];

/**
 * Error codes that, while a client is saying hello (before `welcome`), mean a reconnect with the same hello cannot
 * succeed, by the role that says it. A camera is also refused for a deviceId it cannot prove (`badDeviceSecret`) and
 * for a slot that is not in the grid (`unknownSlot`): it needs a new join URL.
 */
export const FATAL_HELLO_ERRORS: { readonly [R in Role]: readonly ErrorCode[] } = {
  camera: [...REFUSED_HELLO, 'badDeviceSecret', 'unknownSlot'],
  dashboard: REFUSED_HELLO,
  robot: REFUSED_HELLO,
};

/**
 * Error codes that end a welcomed session for good: the hub closes a robot's connection with `badToken` when its read
 * token is revoked. After `welcome` every other error is the answer to one message and the connection carries on.
 */
export const FATAL_SESSION_ERRORS: readonly ErrorCode[] = ['badToken', 'clientTooOld', 'serverTooOld'];

/** True when a client of `role` must stop reconnecting after `code` (`welcomed`: the hub had said welcome on this socket). */
export function isFatalError(role: Role, code: ErrorCode, welcomed: boolean): boolean {
  return (welcomed ? FATAL_SESSION_ERRORS : FATAL_HELLO_ERRORS[role]).includes(code);
}
