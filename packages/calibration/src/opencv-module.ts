// Static import kept in its own module: `loadOpenCV` imports this file dynamically, so opencv.js still loads lazily,
// while the thenable opencv.js object is never the value of an awaited import (test runners' CJS interop proxies
// would forward `then` to it and `await import()` would spin forever).
import * as ns from '@techstark/opencv-js';

/** The raw opencv.js module object (not yet initialised). */
export function openCvModule(): unknown {
  const m = ns as unknown as { default?: unknown; cv?: unknown };
  return m.default ?? m.cv ?? ns;
}
