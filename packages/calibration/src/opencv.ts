/**
 * Lazy, once-only loader of the pinned opencv.js (@techstark/opencv-js 4.12.0-release.1, ~11 MB, ~0.5 s init,
 * ~120 MB). Its module object has a `then()` that returns itself, so `await cv` never settles: we wait for
 * `onRuntimeInitialized`, delete `then`, and resolve with the module.
 */

// A minimal structural type of the parts of opencv.js we call (the package's own typings omit calibrateCameraExtended).
/* eslint-disable @typescript-eslint/no-explicit-any */
export type OpenCV = any;

let loading: Promise<OpenCV> | null = null;

/**
 * Resolves with the initialised opencv.js module. `module`: an already loaded (not yet initialised) opencv.js object
 * to use instead of importing the package — for runners whose CJS interop makes `await import()` adopt its `then`
 * (vitest: pass `createRequire(import.meta.url)('@techstark/opencv-js')`). Only the first call's argument counts.
 */
export function loadOpenCV(module?: unknown): Promise<OpenCV> {
  if (!loading) {
    loading = (async () => {
      const cv: any = module ?? (await import('./opencv-module.ts')).openCvModule();
      await new Promise<void>((resolve, reject) => {
        if (typeof cv.Mat === 'function') {
          resolve();
          return;
        }
        const previous = cv.onRuntimeInitialized;
        cv.onAbort = (what: unknown) => reject(new Error(`opencv.js failed to initialise: ${String(what)}`));
        cv.onRuntimeInitialized = () => {
          if (typeof previous === 'function') previous();
          resolve();
        };
      });
      delete cv.then;
      return cv;
    })();
    loading.catch(() => {
      loading = null;
    });
  }
  return loading;
}
