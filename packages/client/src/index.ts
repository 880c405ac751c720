export { RoundelClient } from './roundel-client.ts';
export type { RoundelClientOptions, RoundelClientEvents, ClientError, ClientState, Targets, Stream } from './roundel-client.ts';
export { fromWebSocketCtor, SocketState } from './socket.ts';
export type { MinimalSocket, WebSocketLike, WebSocketCtor, WebSocketCtorOptions } from './socket.ts';
export { backoffDelayMs, resolveBackoff, DEFAULT_BACKOFF } from './backoff.ts';
export type { BackoffOptions } from './backoff.ts';
export { Emitter } from './emitter.ts';
export { markerTargetId, markerIdOf, MAX_MARKER_ID } from './marker-id.ts';
