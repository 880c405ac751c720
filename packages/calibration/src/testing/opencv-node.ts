import { createRequire } from 'node:module';
import { loadOpenCV } from '../opencv.ts';

/** Loads opencv.js with require(): vitest's ESM interop would forward `then` to the module and hang `await import()`. */
export function loadOpenCVForTests(): ReturnType<typeof loadOpenCV> {
  return loadOpenCV(createRequire(import.meta.url)('@techstark/opencv-js'));
}
