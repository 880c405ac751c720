// The socket the client talks through (foxglove IWebSocket style): Node `ws`, the browser WebSocket and test fakes fit.

/** WebSocket readyState values. */
export const SocketState = { CONNECTING: 0, OPEN: 1, CLOSING: 2, CLOSED: 3 } as const;

export interface MinimalSocket {
  /** 0 connecting, 1 open, 2 closing, 3 closed. */
  readonly readyState: number;
  /** Bytes queued and not yet sent, when the transport tells (browser WebSocket and ws do). */
  readonly bufferedAmount?: number;
  send(data: string): void;
  close(code?: number, reason?: string): void;
  onopen: ((ev?: unknown) => void) | null;
  onclose: ((ev: { code?: number; reason?: string }) => void) | null;
  onerror: ((ev: unknown) => void) | null;
  /** `data` is a string for text frames; ArrayBuffer or Uint8Array (Node Buffer) for binary ones. */
  onmessage: ((ev: { data: unknown }) => void) | null;
}

/** What fromWebSocketCtor needs of a WebSocket instance (the browser's and ws's both qualify). */
export interface WebSocketLike {
  readonly readyState: number;
  readonly bufferedAmount?: number;
  binaryType?: string;
  send(data: string): void;
  close(code?: number, reason?: string): void;
  // `any`: the browser and ws type their handler events differently; the adapter only reads code, reason and data.
  onopen: ((ev: any) => void) | null;
  onclose: ((ev: any) => void) | null;
  onerror: ((ev: any) => void) | null;
  onmessage: ((ev: any) => void) | null;
}

export type WebSocketCtor = new (url: string, protocols?: string | string[], options?: any) => WebSocketLike;

export interface WebSocketCtorOptions {
  /** Sub-protocols passed to the constructor. */
  protocols?: string | string[];
  /** Third constructor argument, for `ws` only, e.g. `{ ca }` to trust the hub's CA, or `{ rejectUnauthorized: false }`. */
  options?: unknown;
}

/**
 * Adapts a WebSocket class to `createSocket`: `fromWebSocketCtor(WebSocket)` in a browser,
 * `fromWebSocketCtor(WebSocket, { options: { ca } })` with `import { WebSocket } from 'ws'` in Node.
 */
export function fromWebSocketCtor(Ctor: WebSocketCtor, ctorOptions: WebSocketCtorOptions = {}): (url: string) => MinimalSocket {
  if (typeof Ctor !== 'function') throw new TypeError('fromWebSocketCtor: WebSocketClass must be a WebSocket constructor');
  return (url: string) => {
    const ws =
      ctorOptions.options === undefined ? new Ctor(url, ctorOptions.protocols) : new Ctor(url, ctorOptions.protocols, ctorOptions.options);
    if ('binaryType' in ws) ws.binaryType = 'arraybuffer';
    const socket: MinimalSocket = {
      get readyState() {
        return ws.readyState;
      },
      get bufferedAmount() {
        return ws.bufferedAmount;
      },
      send: (data) => ws.send(data),
      close: (code, reason) => ws.close(code, reason),
      onopen: null,
      onclose: null,
      onerror: null,
      onmessage: null,
    };
    ws.onopen = (ev: unknown) => socket.onopen?.(ev);
    ws.onclose = (ev: { code?: number; reason?: unknown }) =>
      socket.onclose?.({ code: ev?.code, reason: typeof ev?.reason === 'string' ? ev.reason : String(ev?.reason ?? '') });
    ws.onerror = (ev: unknown) => socket.onerror?.(ev);
    ws.onmessage = (ev: { data: unknown }) => socket.onmessage?.({ data: ev.data });
    return socket;
  };
}
