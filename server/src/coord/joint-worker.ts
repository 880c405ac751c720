// The worker thread of registration from passes (joint-background.ts): each message is one solve of a snapshot; the
// hub's event loop never waits for it. Pure data in, pure data out.
import { parentPort, workerData } from 'node:worker_threads';
import { JointRegistration, type JointRegistrationOptions, type JointSnapshot } from './joint-registration.ts';

if (!parentPort) throw new Error('joint-worker.ts runs as a worker thread (joint-background.ts starts it)');
const port = parentPort;
const joint = new JointRegistration(workerData as JointRegistrationOptions);
port.on('message', (s: JointSnapshot) => {
  try {
    joint.load(s);
    const result = joint.solve();
    port.postMessage({ version: s.version, result, est: joint.estimate() });
  } catch (err) {
    port.postMessage({ version: s.version, error: err instanceof Error ? err.message : String(err) });
  }
});
