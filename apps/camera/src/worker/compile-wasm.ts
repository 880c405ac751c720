// Compiles the detector's wasm in a worker: streaming when the hub sends application/wasm, else from the bytes.
export async function compileWasm(url: string): Promise<WebAssembly.Module> {
  try {
    return await WebAssembly.compileStreaming(fetch(url));
  } catch {
    // wrong Content-Type (some static servers): compile from the bytes instead
    return WebAssembly.compile(await (await fetch(url)).arrayBuffer());
  }
}
