// A camera's lag in the cameras panel: what the hub does with it, in words.
import type { CameraInfo } from '@roundel/protocol';

/** What the hub does with a camera's lag, in words: corrected (capture times moved back), or why not yet. */
export function lagNote(lag: NonNullable<CameraInfo['lag']>): string {
  const from = lag.source === 'registration' ? ' (solved with its registration)' : '';
  if (lag.corrected) return `, corrected${from}: its capture times are moved back ${lag.ms.toFixed(0)} ms`;
  return lag.ms >= 3 ? `, not corrected${from} (only once the camera is registered and the lag stands clear of its noise)` : '';
}
