import { describe, expect, test } from 'vitest';
import { joinTarget, parseJoinInput } from './join.ts';
import { defaultCameraModel } from '@roundel/geometry';
import { computeEdgeDistances as edgeDistances } from '@roundel/protocol';
import { cameraForFrame, locateTargets } from './worker/locate.ts';

describe('join URL', () => {
  const page = { protocol: 'https:', host: '192.168.1.20:8443' };
  test('slot and token from the join URL, WebSocket on the same host', () => {
    expect(parseJoinInput('https://192.168.1.20:8443/camera/?slot=r0c1&token=abc.def', page)).toEqual({
      token: 'abc.def',
      slot: 'r0c1',
      wsUrl: 'wss://192.168.1.20:8443/ws',
      hubLabel: '192.168.1.20:8443',
    });
  });
  test('no token → null (the page shows the join form); a bad slot is dropped', () => {
    expect(parseJoinInput('https://h/camera/?slot=r0c1', page)).toBeNull();
    expect(parseJoinInput('https://h/camera/?slot=nope&token=t', page)?.slot).toBeUndefined();
  });
  test('hub= names another hub (always wss); a plain-http dev page uses its own proxy over ws', () => {
    const dev = { protocol: 'http:', host: 'localhost:5173' };
    expect(parseJoinInput('http://localhost:5173/camera/?token=t&hub=127.0.0.1:8443', dev)?.wsUrl).toBe('wss://127.0.0.1:8443/ws');
    expect(parseJoinInput('http://localhost:5173/camera/?token=t', dev)?.wsUrl).toBe('ws://localhost:5173/ws');
  });
  test('the join form: a pasted join link as it is, a hub address with a token, else null', () => {
    expect(joinTarget('192.168.1.20:8443/camera/?slot=r0c1&token=t', '')).toBe('https://192.168.1.20:8443/camera/?slot=r0c1&token=t');
    expect(joinTarget('192.168.1.20:8443', 'a b')).toBe('https://192.168.1.20:8443/camera/?token=a%20b');
    expect(joinTarget('192.168.1.20:8443', '')).toBeNull();
    expect(joinTarget('http://[bad', 't')).toBeNull();
  });
});

describe('locate', () => {
  test('default camera: 60° horizontal field of view, centred principal point', () => {
    const c = defaultCameraModel(1280, 720);
    expect(c.fx).toBeCloseTo(640 / Math.tan(Math.PI / 6), 9);
    expect([c.cx, c.cy]).toEqual([639.5, 359.5]);
  });
  test('a calibration scales to another size of the same aspect, not to another aspect', () => {
    const c = defaultCameraModel(1280, 720);
    const s = cameraForFrame(c, 640, 360)!;
    expect(s.fx).toBeCloseTo(c.fx / 2, 9);
    expect(s.cx).toBeCloseTo(319.5, 9);
    expect(cameraForFrame(c, 640, 480)).toBeNull();
  });
  test('edge distances of a circle of radius 10 at (100, 50) in 640x480', () => {
    expect(edgeDistances({ cx: 100, cy: 50, a: 10, b: 10, angle: 0 }, 640, 480)).toEqual({
      left: 90.5,
      right: 529.5,
      top: 40.5,
      bottom: 419.5,
    });
  });
  test('a fronto-parallel ring 1 m ahead on the axis is located at z = 1 m', () => {
    const cam = defaultCameraModel(640, 480);
    const r = (0.122 / 2) * cam.fx,
      ri = (0.05 / 2) * cam.fx;
    const ell = (rad: number) => ({ cx: cam.cx, cy: cam.cy, a: rad, b: rad * 0.9999, angle: 0 });
    const [t] = locateTargets(
      [
        {
          outer: ell(r),
          inner: ell(ri),
          outerPixels: 1,
          innerPixels: 1,
          ringBrightness: 30,
          discBrightness: 220,
          threshold: 125,
          score: 0.9,
          bbox: { x0: 0, y0: 0, x1: 1, y1: 1 },
          blurSigmaPx: 0.5,
        },
      ],
      cam,
      { outerDiameterM: 0.122, innerDiameterM: 0.05, pixelNoisePx: 0.1 },
      640,
      480,
    );
    expect(t.positionCam![2]).toBeCloseTo(1, 3);
    expect(Math.abs(t.positionCam![0])).toBeLessThan(1e-3);
    expect(t.u).toBeCloseTo(cam.cx, 3);
    expect(t.stdM).not.toBeNull();
  });
});
