// One /ws socket from open to close: its session, the hello timeout, and each message through the rate limit to the
// handler of its role (admission before hello, camera messages, consumer and admin messages).
import type { WebSocket } from 'ws';
import { parseMessage } from '@roundel/protocol';
import type { RateLimiter } from '../limits.ts';
import { leaveCamera, onHello } from './admission.ts';
import { onConsumerMessage } from './admin-messages.ts';
import { onCameraFrame } from './camera-messages.ts';
import { errorText, type HubContext } from './context.ts';
import { newSession, type Session } from './session.ts';
import { refuse, sendError } from './sockets.ts';

/** A new /ws socket: a session that must say hello within helloTimeoutMs. */
export function onConnection(ctx: HubContext, ws: WebSocket): void {
  const s = newSession(ws);
  ctx.sessions.all.add(s);
  ctx.stats.connections++;
  s.helloTimer = setTimeout(() => refuse(ctx, s, 'notAuthenticated', `no hello within ${ctx.o.helloTimeoutMs} ms`), ctx.o.helloTimeoutMs);
  ws.on('message', (data, isBinary) =>
    onMessage(ctx, s, Buffer.isBuffer(data) ? data : Array.isArray(data) ? Buffer.concat(data) : Buffer.from(data), isBinary),
  );
  ws.on('error', (err) => ctx.log.debug(`socket error: ${errorText(err)}`));
  ws.on('close', () => {
    if (s.helloTimer) clearTimeout(s.helloTimer);
    ctx.sessions.all.delete(s);
    ctx.sessions.consumers.delete(s);
    leaveCamera(ctx, s);
  });
}

export function onMessage(ctx: HubContext, s: Session, data: Buffer, isBinary: boolean): void {
  if (s.closing) return;
  const { o, stats, log } = ctx;
  stats.messagesIn++;
  const receiveMs = ctx.now();
  if (s.role === null) return beforeHello(ctx, s, data, isBinary);
  const verdict = (s.limiter as RateLimiter).check(receiveMs);
  if (verdict !== 'pass') {
    if (verdict === 'reply')
      sendError(
        ctx,
        s,
        'rateLimited',
        `more than ${s.role === 'camera' ? o.cameraRatePerS : o.consumerRatePerS} messages per second; dropping messages`,
      );
    else if (verdict === 'close') refuse(ctx, s, 'rateLimited', 'sustained flooding; closing the connection');
    return;
  }
  try {
    if (s.role === 'camera') return onCameraFrame(ctx, s, data, isBinary, receiveMs);
    const r = parseMessage('consumerToHub', isBinary ? data : data.toString('utf8'), { maxBytes: o.maxMessageBytes });
    if (!r.ok) return sendError(ctx, s, r.code, r.message, r.ref);
    onConsumerMessage(ctx, s, r.message);
  } catch (err) {
    stats.internalErrors++;
    log.error(`handling a ${s.role} message failed: ${errorText(err)}`);
    sendError(ctx, s, 'internal', 'the hub failed while handling this message; the connection carries on');
  }
}

/** Before hello: exactly one error, then close. */
function beforeHello(ctx: HubContext, s: Session, data: Buffer, isBinary: boolean): void {
  const r = parseMessage('clientToHub', isBinary ? data : data.toString('utf8'), { maxBytes: ctx.o.maxMessageBytes });
  if (!r.ok) {
    const looksLikeHello = r.ref === 'hello';
    if (r.code === 'clientTooOld' || r.code === 'serverTooOld') return refuse(ctx, s, r.code, r.message);
    if (looksLikeHello && /^token\b/.test(r.message)) return refuse(ctx, s, 'badToken', `hello: ${r.message}`);
    if (looksLikeHello) return refuse(ctx, s, 'badMessage', `hello: ${r.message}`);
    return refuse(ctx, s, 'notAuthenticated', `the first message must be a valid hello (${r.code}: ${r.message.slice(0, 200)})`);
  }
  if (r.message.type !== 'hello') return refuse(ctx, s, 'notAuthenticated', `the first message must be hello, got ${r.message.type}`);
  try {
    onHello(ctx, s, r.message);
  } catch (err) {
    ctx.stats.internalErrors++;
    ctx.log.error(`hello failed: ${errorText(err)}`);
    refuse(ctx, s, 'internal', 'the hub failed while handling hello');
  }
}
