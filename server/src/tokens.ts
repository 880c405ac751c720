import { createHash, createHmac, randomBytes, timingSafeEqual } from 'node:crypto';

/** 32 random bytes as base64url (43 characters). */
export function randomToken(bytes = 32): string {
  return randomBytes(bytes).toString('base64url');
}

/**
 * The join token of one slot: HMAC-SHA256(secret, "join:" + slotId), base64url, first 128 bits (22 characters, short
 * enough for a small QR). After the slot's token was rotated n times the message is "join:" + slotId + ":" + n.
 */
export function joinToken(secret: string, slotId: string, rotation = 0): string {
  return createHmac('sha256', secret)
    .update('join:' + slotId + (rotation > 0 ? `:${rotation}` : ''))
    .digest()
    .subarray(0, 16)
    .toString('base64url');
}

/** SHA-256 of a device secret, hex: what devices.json keeps (the secret itself stays on the phone). */
export function secretDigest(secret: string): string {
  return createHash('sha256').update(secret, 'utf8').digest('hex');
}

/** Constant-time comparison of two token strings (false for different lengths without leaking where they differ). */
export function tokenEquals(given: unknown, expected: string): boolean {
  if (typeof given !== 'string' || expected.length === 0) return false;
  const a = Buffer.from(given, 'utf8');
  const b = Buffer.from(expected, 'utf8');
  if (a.length !== b.length) {
    timingSafeEqual(b, b);
    return false;
  }
  return timingSafeEqual(a, b);
}

/** Tokens a user may pass by hand: 16–256 characters from the URL-safe set. */
export const TOKEN_PATTERN = /^[A-Za-z0-9._~-]{16,256}$/;

/** Join tokens by slot: an HMAC each, computed once; a slot's token changes only when it is rotated. */
export class JoinTokens {
  private readonly cache = new Map<string, string>();

  /** `stored.joinRotations` is the stored slot → rotation count; rotate() updates it in place (the caller persists it). */
  constructor(
    private readonly secret: string,
    private readonly stored: { joinRotations?: Record<string, number> },
  ) {}

  /** The join token of a slot (or `any`). */
  get(slot: string): string {
    let t = this.cache.get(slot);
    if (t === undefined) {
      t = joinToken(this.secret, slot, this.stored.joinRotations?.[slot] ?? 0);
      if (this.cache.size < 20_000) this.cache.set(slot, t);
    }
    return t;
  }

  /** Gives a slot a new token: its old one (and every QR code of it) is refused from now on. */
  rotate(slot: string): void {
    const r = (this.stored.joinRotations ??= {});
    r[slot] = (r[slot] ?? 0) + 1;
    this.cache.delete(slot);
  }
}
