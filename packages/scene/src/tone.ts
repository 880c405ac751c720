// Tone curves of a camera: how linear light (0..1, 1 = sensor full well) becomes the 0..1 output a JPEG or a
// video frame stores. The print's grey levels are sRGB-encoded reflectances (what a printer is asked for).

/** sRGB electro-optical transfer (IEC 61966-2-1): encoded 0..1 → linear 0..1. */
export function srgbToLinear(v: number): number {
  return v <= 0.04045 ? v / 12.92 : ((v + 0.055) / 1.055) ** 2.4;
}

/** sRGB opto-electronic transfer: linear 0..1 → encoded 0..1. */
export function linearToSrgb(v: number): number {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * v ** (1 / 2.4) - 0.055;
}

/**
 * A camera's tone curve. 'none': no linear-light stage at all (grey levels are treated as the light itself, as
 * renderScene does). 'srgb': the sRGB curve. `{ gamma }`: a pure power law out = lin^(1/gamma). `{ filmic }`:
 * sRGB followed by a symmetric S-curve s(x) = x^c / (x^c + (1 − x)^c) with c = filmic (1 = plain sRGB; slope c at
 * mid-grey, 0 and 1 fixed), the contrast boost phone pipelines apply.
 */
export type ToneCurve = 'none' | 'srgb' | { gamma: number } | { filmic: number };

/** Validates a tone curve; throws naming the field. */
export function checkTone(t: ToneCurve, where = 'tone'): ToneCurve {
  if (t === 'none' || t === 'srgb') return t;
  if (t && typeof t === 'object') {
    if ('gamma' in t && Number.isFinite(t.gamma) && t.gamma >= 0.5 && t.gamma <= 4) return t;
    if ('filmic' in t && Number.isFinite(t.filmic) && t.filmic >= 0.5 && t.filmic <= 4) return t;
  }
  throw new Error(`${where}: expected 'none', 'srgb', { gamma: 0.5..4 } or { filmic: 0.5..4 }, got ${JSON.stringify(t)}`);
}

/** The tone curve as a function of linear 0..1 (clamped) → output 0..1. */
export function toneFunction(t: ToneCurve): (lin: number) => number {
  checkTone(t);
  if (t === 'none') return (x) => (x < 0 ? 0 : x > 1 ? 1 : x);
  if (t === 'srgb') return (x) => linearToSrgb(x < 0 ? 0 : x > 1 ? 1 : x);
  if ('gamma' in t) {
    const g = 1 / t.gamma;
    return (x) => (x <= 0 ? 0 : x >= 1 ? 1 : x ** g);
  }
  const c = t.filmic;
  return (x) => {
    const s = linearToSrgb(x < 0 ? 0 : x > 1 ? 1 : x);
    const a = s ** c,
      b = (1 - s) ** c;
    return a + b > 0 ? a / (a + b) : 0;
  };
}

/** Inverse of toneFunction by bisection (for tests and for predicting where an edge's mid-level falls in linear light). */
export function inverseTone(t: ToneCurve, out: number): number {
  const f = toneFunction(t);
  let lo = 0,
    hi = 1;
  for (let k = 0; k < 60; k++) {
    const m = (lo + hi) / 2;
    if (f(m) < out) lo = m;
    else hi = m;
  }
  return (lo + hi) / 2;
}

/** Standard normal CDF (Abramowitz & Stegun 7.1.26, |error| < 1.5e-7). */
export function normalCdf(x: number): number {
  const z = Math.abs(x) / Math.SQRT2,
    t = 1 / (1 + 0.3275911 * z);
  const erf = 1 - t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429)))) * Math.exp(-z * z);
  return x >= 0 ? 0.5 * (1 + erf) : 0.5 * (1 - erf);
}

/**
 * Where the local mid-level of a straight step edge between print greys `dark` and `bright` (0..255, sRGB-encoded
 * unless tone is 'none') lands after the camera: the light (× exposure) is blurred by a Gaussian of `sigmaPx`, clipped
 * at full well (255), encoded by `tone`; the mid-level is halfway between the two output plateaus. Returns the
 * distance in px from the true edge toward the dark side (positive = bright bleeds into dark: a black ring looks
 * thinner). This is what bloom (exposure > 1) and a tone curve do to the apparent ring radii.
 */
export function blurredEdgeShiftPx(o: { dark: number; bright: number; sigmaPx: number; exposure?: number; tone?: ToneCurve }): number {
  const tone = o.tone ?? 'none',
    f = toneFunction(tone),
    g = o.exposure ?? 1;
  const lin = (v: number): number => (tone === 'none' ? v / 255 : srgbToLinear(v / 255));
  const k = lin(o.dark) * g,
    a = lin(o.bright) * g;
  const out = (x: number): number => f(Math.min(1, k + (a - k) * normalCdf(x / o.sigmaPx)));
  const midOut = (out(-1e9) + out(1e9)) / 2;
  // out is increasing in x (bright side at +x); find out(x) = midOut
  let lo = -10 * o.sigmaPx,
    hi = 10 * o.sigmaPx;
  for (let it = 0; it < 80; it++) {
    const m = (lo + hi) / 2;
    if (out(m) < midOut) lo = m;
    else hi = m;
  }
  return -(lo + hi) / 2;
}
