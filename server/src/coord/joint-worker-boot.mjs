// Starts joint-worker.ts in a worker thread: a worker does not inherit the hub's TypeScript loader (tsx), so it
// registers it itself, then loads the worker. Plain JavaScript, the one file here that Node runs as it is.
import { register } from 'tsx/esm/api';

register();
await import('./joint-worker.ts');
