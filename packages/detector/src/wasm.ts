// Loading detector.wasm: its exports, instantiation, and the check that it was built from the record layout this
// wrapper reads with (src/layout.ts; assembly/index.ts exports every layout constant as a wasm global).

import * as layout from './layout.ts';

/** The wasm core's exported functions (assembly/index.ts) and memory; the layout globals are read by checkLayout. */
export interface CoreExports {
  memory: { buffer: ArrayBuffer; grow(pages: number): number };
  heapBase(): number;
  scratchBytes(): number;
  setLayout(
    w: number,
    h: number,
    luma: number,
    label: number,
    queue: number,
    blk: number,
    res: number,
    rescap: number,
    blob: number,
    blobcap: number,
    params: number,
    scratch: number,
  ): void;
  blockBytes(w: number, h: number): number;
  beginFrame(): void;
  resultCount(): number;
  blobResultCount(): number;
  labelEpoch(): number;
  lumaFromRGBA(rgba: number): void;
  invertLuma(): void;
  blockStats(): void;
  blockGridWidth(): number;
  blockGridHeight(): number;
  scanFull(): number;
  newLabelEpoch(): void;
  labelFound(growPx: number): number;
  trackFast(
    ocx: number,
    ocy: number,
    oa: number,
    ob: number,
    oang: number,
    icx: number,
    icy: number,
    ia: number,
    ib: number,
    iang: number,
    thr: number,
  ): number;
  trackRecentre(
    ocx: number,
    ocy: number,
    oa: number,
    ob: number,
    oang: number,
    icx: number,
    icy: number,
    ia: number,
    ib: number,
    iang: number,
    thr: number,
  ): number;
  searchTrack(cx: number, cy: number, reach: number, x0: number, y0: number, x1: number, y1: number, thr: number): number;
  searchRegion(x0: number, y0: number, x1: number, y1: number, thr: number): number;
  scanBlobs(thr: number, minPix: number, maxPix: number): number;
  statsPtr(): number;
  setProbes(p: number, n: number): void;
}

interface WasmApi {
  Module: new (bytes: ArrayBuffer | ArrayBufferView) => object;
  Instance: new (m: object, imports: object) => { exports: unknown };
  instantiate(m: object, imports: object): Promise<{ exports: unknown }>;
  compile(bytes: ArrayBuffer | ArrayBufferView): Promise<object>;
}

/** The layout constants (name → value) of src/layout.ts. */
export type Layout = Readonly<Record<string, number>>;

/** src/layout.ts as a name → value table. */
export const wrapperLayout: Layout = Object.freeze(
  Object.fromEntries(Object.entries(layout).filter(([, v]) => typeof v === 'number')) as Record<string, number>,
);

/** The wasm globals among a module's exports (name → value): the layout it was built with. */
export function exportedLayout(exports: object): Layout {
  const out: Record<string, number> = {};
  for (const [name, g] of Object.entries(exports)) {
    if (typeof g === 'object' && g !== null && 'value' in g) out[name] = Number((g as { value: unknown }).value);
  }
  return out;
}

/**
 * Every disagreement between the layout a module was built with and the one this wrapper reads with: a field
 * missing on either side or with another value. Empty when they are the same.
 */
export function layoutMismatches(built: Layout, expected: Layout = wrapperLayout): string[] {
  const out: string[] = [];
  for (const [name, v] of Object.entries(expected)) {
    if (!(name in built)) out.push(`${name} missing from detector.wasm`);
    else if (built[name] !== v) out.push(`${name} is ${built[name]} in detector.wasm, ${v} in src/layout.ts`);
  }
  for (const name of Object.keys(built)) if (!(name in expected)) out.push(`${name} in detector.wasm is not in src/layout.ts`);
  return out;
}

/** Instantiates detector.wasm from its bytes or a compiled module and checks its record layout. */
export async function instantiateCore(wasm: ArrayBuffer | ArrayBufferView | object): Promise<CoreExports> {
  const WA = (globalThis as unknown as { WebAssembly: WasmApi }).WebAssembly;
  let module: object;
  if (wasm instanceof ArrayBuffer || ArrayBuffer.isView(wasm)) module = await WA.compile(wasm as ArrayBuffer);
  else if (wasm instanceof WA.Module) module = wasm;
  else throw new Error('createDetector: wasm must be the detector.wasm bytes (ArrayBuffer / Uint8Array) or a WebAssembly.Module');
  const instance = await WA.instantiate(module, {
    env: {
      abort: () => {
        throw new Error('detector.wasm aborted');
      },
    },
  });
  const exports = instance.exports as object;
  const bad = layoutMismatches(exportedLayout(exports));
  if (bad.length > 0) {
    throw new Error(
      `createDetector: detector.wasm was built from another record layout (${bad.join('; ')}); rebuild it (npm run build:wasm)`,
    );
  }
  return exports as CoreExports;
}
