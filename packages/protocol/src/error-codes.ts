import { z } from 'zod';

/** Meaning of every stable error code; SPEC.md and server/README.md list the same text. */
export const ERROR_CODE_DESCRIPTIONS = {
  badJson: 'The frame is not valid UTF-8 JSON.',
  badMessage:
    'The JSON does not match the schema of its `type`; `message` names the path of the first problem, e.g. "targets.0.ellipse.a: expected number, received string".',
  unknownType: 'The `type` is not a message this side accepts in this direction.',
  forbidden:
    "The message exists but this connection's role may not send it (e.g. a robot sending `setGrid`, a camera sending `subscribe`).",
  notAuthenticated: 'A message other than `hello` arrived before a successful `hello`; the hub replies and closes.',
  badToken: 'The token in `hello` is missing, malformed, expired or not valid for the requested role (or slot).',
  duplicateHello: 'A second `hello` on an authenticated connection; ignored, the connection stays.',
  clientTooOld: "The client's protocolVersion is lower than the hub's; update the client. Sent then closed.",
  serverTooOld: "The client's protocolVersion is higher than the hub's; update the hub. Sent then closed.",
  tooLarge: 'The frame exceeds the per-connection size limit (default 1 MiB); the message is dropped.',
  rateLimited: 'The connection sends more messages per second than allowed; messages are dropped until the rate falls.',
  slotTaken: 'The requested slot is held by another connected camera.',
  noFreeSlot: 'A camera joined without a slot and every slot of the grid is taken.',
  unknownSlot: 'The slot id is not part of the current grid (slot ids look like r0c1).',
  unknownCamera: 'No camera with this deviceId is known to the hub.',
  unknownTarget: 'The target id is not (or no longer) tracked.',
  badCalibration: 'The calibration is out of range or does not match the camera resolution.',
  badGrid: 'The grid configuration is not usable (e.g. offsets for slots outside rows × cols).',
  badSettings: 'A settings change was rejected (values out of range, or inconsistent such as inner ≥ outer diameter).',
  badWorldFrame: 'The world frame cannot be computed (e.g. the four markers are not all visible).',
  recordingFailed: 'Recording could not be started or stopped (e.g. the data directory is not writable).',
  overBudget:
    "A camera's frames cost more hub time per second than its budget, or a frame carried more targets than `detector.maxTargets`; its frames are dropped (or trimmed to the best-scored targets) until it is back under budget. Other cameras are not affected.",
  badDeviceSecret:
    "The `hello` names a deviceId the hub knows, without that device's secret (from its first `welcome`); a deviceId alone proves nothing, so the connected phone keeps its slot. Sent then closed.",
  internal: 'The hub failed while handling a valid message; the connection and the hub carry on.',
} as const;

/** Stable error codes, sent in `error.code`; never renamed, only added to. */
export const ErrorCode = z.enum(
  Object.keys(ERROR_CODE_DESCRIPTIONS) as [keyof typeof ERROR_CODE_DESCRIPTIONS, ...(keyof typeof ERROR_CODE_DESCRIPTIONS)[]],
);
export type ErrorCode = z.infer<typeof ErrorCode>;

export const ERROR_CODES: readonly ErrorCode[] = ErrorCode.options;
