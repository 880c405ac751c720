/** The one protocol version; each side sends it first (`hello` from clients, `welcome` from the hub). */
export const PROTOCOL_VERSION = 1;

export type VersionCheck = { ok: true } | { ok: false; code: 'clientTooOld' | 'serverTooOld'; message: string };

/**
 * Compares a client's and the hub's protocol versions. Versions must match exactly; the named reason
 * says which side to update. Both arguments default to this build's PROTOCOL_VERSION.
 */
export function checkProtocolVersion(clientVersion: number, serverVersion: number = PROTOCOL_VERSION): VersionCheck {
  if (clientVersion === serverVersion) return { ok: true };
  if (clientVersion < serverVersion) {
    return {
      ok: false,
      code: 'clientTooOld',
      message: `client speaks protocol ${clientVersion}, hub speaks ${serverVersion}: update the client`,
    };
  }
  return {
    ok: false,
    code: 'serverTooOld',
    message: `client speaks protocol ${clientVersion}, hub speaks ${serverVersion}: update the hub`,
  };
}
