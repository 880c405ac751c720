// Calibration files into a phone: `npm run calibrate` makes a file from rendered views of the circle sheet; the built
// camera page imports it and the OpenCV YAML, OpenCV XML and ROS camera_info files labs hold; after each import the
// real hub holds exactly that phone's calibration, and with the calibrate-CLI file the phone tracks markers seen
// through a distorted lens where the uncalibrated default lens misplaces them.
import { execFileSync, spawnSync } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import https from 'node:https';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium, type BrowserContext, type Page } from 'playwright-core';
import { afterAll, beforeAll, describe, expect, test } from 'vitest';
import { readCalibrationFile, writeCalibrationFile } from '@roundel/calibration';
import { encodePNG, facingCamera, renderScene, rotationFromTiltYaw, Y4MWriter, type CameraModel, type Vec3 } from '@roundel/scene';
import { CHROMIUM_ARGS, getJson, sleep, until } from './browser-helpers.ts';
import { connectDashboard, connectRobot, startHub, type Msg, type TestClient, type TestHub } from './hub-helpers.ts';

const root = fileURLToPath(new URL('..', import.meta.url));
const W = 640,
  H = 480;
/** The phone's real lens: strong barrel distortion, so a wrong model shows in the positions. */
const LENS: CameraModel = {
  width: W,
  height: H,
  fx: 560,
  fy: 560.5,
  cx: 322.4,
  cy: 238.1,
  k1: -0.22,
  k2: 0.09,
  p1: 0.0004,
  p2: -0.0003,
  k3: 0,
};
/** Markers in the camera frame (m): one near the centre, two near corners where distortion moves them most. */
const MARKERS: Vec3[] = [
  [0.05, 0.02, 1.3],
  [-0.5, -0.33, 1.45],
  [0.5, 0.34, 1.5],
];
const VIEWS: [number, number, number, number, number, number][] = [
  [0, 0, 0.5, 0, 0, 0],
  [-0.1, -0.07, 0.55, 0.6, 0.3, 0.2],
  [0.1, -0.07, 0.55, 0.6, 2.0, -0.3],
  [-0.1, 0.07, 0.55, 0.6, 3.5, 1.4],
  [0.1, 0.07, 0.55, 0.6, 5.0, 1.7],
  [0, -0.06, 0.55, 0.5, 1.2, 0.1],
  [0, 0.06, 0.55, 0.5, 4.4, -0.2],
  [-0.09, 0, 0.55, 0.4, 0, 1.6],
  [0.09, 0, 0.55, 0.4, 1.6, 0],
];

// What other tools write, with numbers of their own so each import is told apart at the hub.
const opencvYaml = (c: CameraModel) => `%YAML:1.0
---
calibration_time: "Thu Dec 17 10:00:00 2026"
nr_of_frames: 20
image_width: ${c.width}
image_height: ${c.height}
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ ${c.fx}, 0., ${c.cx}, 0., ${c.fy}, ${c.cy}, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ ${c.k1}, ${c.k2}, ${c.p1}, ${c.p2}, ${c.k3} ]
avg_reprojection_error: 0.21
`;
const opencvXml = (c: CameraModel) => `<?xml version="1.0"?>
<opencv_storage>
<image_width>${c.width}</image_width>
<image_height>${c.height}</image_height>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    ${c.fx} 0. ${c.cx} 0. ${c.fy} ${c.cy} 0. 0. 1.</data></camera_matrix>
<distortion_coefficients type_id="opencv-matrix">
  <rows>5</rows>
  <cols>1</cols>
  <dt>d</dt>
  <data>
    ${c.k1} ${c.k2} ${c.p1} ${c.p2} ${c.k3}</data></distortion_coefficients>
<avg_reprojection_error>0.3</avg_reprojection_error>
</opencv_storage>
`;
const rosYaml = (c: CameraModel) => `image_width: ${c.width}
image_height: ${c.height}
camera_name: lab_phone
camera_matrix:
  rows: 3
  cols: 3
  data: [${c.fx}, 0.0, ${c.cx}, 0.0, ${c.fy}, ${c.cy}, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [${c.k1}, ${c.k2}, ${c.p1}, ${c.p2}, ${c.k3}]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [${c.fx}, 0.0, ${c.cx}, 0.0, 0.0, ${c.fy}, ${c.cy}, 0.0, 0.0, 0.0, 1.0, 0.0]
`;

const KEYS = ['width', 'height', 'fx', 'fy', 'cx', 'cy', 'k1', 'k2', 'p1', 'p2', 'k3'] as const;
const cameraOf = (x: Record<string, unknown>) => Object.fromEntries(KEYS.map((k) => [k, x[k]]));

const work = mkdtempSync(join(tmpdir(), 'roundel-calfiles-'));
let hub: TestHub;
let context: BrowserContext;
let page: Page;
let robot: TestClient;
let cliFile: string;
let worldFromCamera: { R: number[]; t: number[] };

beforeAll(async () => {
  execFileSync('npm', ['run', '--silent', 'build:wasm'], { cwd: root, stdio: 'ignore' });
  execFileSync('npm', ['run', '--silent', 'build', '-w', '@roundel/camera'], { cwd: root, stdio: 'ignore' });
  // Views of the sheet through the lens, calibrated by the CLI as a user would.
  mkdirSync(join(work, 'views'));
  VIEWS.forEach(([x, y, z, tilt, axis, spin], k) => {
    const f = renderScene({
      camera: LENS,
      objects: [
        {
          kind: 'circleGrid',
          position: [x, y, z],
          R: rotationFromTiltYaw(tilt, axis, spin),
          rows: 11,
          cols: 4,
          spacingM: 0.02,
          dotDiameterM: 0.01,
        },
      ],
      supersample: 2,
      noiseSigma: 1,
      seed: k + 1,
    });
    writeFileSync(join(work, 'views', `v${k}.png`), encodePNG(f.luma, W, H));
  });
  cliFile = join(work, 'phone-calibration.json');
  const cal = spawnSync(
    join(root, 'node_modules', '.bin', 'tsx'),
    [join(root, 'tools', 'src', 'calibrate.ts'), '--out', cliFile, join(work, 'views')],
    { cwd: root, encoding: 'utf8', timeout: 120_000 },
  );
  if (cal.status !== 0) throw new Error(`npm run calibrate failed: ${cal.stderr}`);
  // The phone's camera: the markers, still, through the same lens.
  const writer = new Y4MWriter(join(work, 'markers.y4m'), W, H, 30);
  for (let i = 0; i < 60; i++) {
    const f = renderScene({
      camera: LENS,
      objects: MARKERS.map((p, k) => ({ kind: 'roundel' as const, position: p, R: facingCamera(p, 0.25, k) })),
      supersample: 2,
      background: 110,
      noiseSigma: 0.8,
      seed: i + 1,
    });
    await writer.write(f.luma);
  }
  await writer.close();
  hub = await startHub({ dataDir: join(work, 'hub') });
  const d = await connectDashboard(hub);
  const config = await d.next('config');
  d.close();
  worldFromCamera = (config.slots as { slot: string; worldFromCamera: { R: number[]; t: number[] } }[]).find(
    (s) => s.slot === 'r0c0',
  )!.worldFromCamera;
  robot = await connectRobot(hub);
  context = await chromium.launchPersistentContext(join(work, 'profile'), {
    executablePath: '/usr/bin/chromium',
    headless: true,
    ignoreHTTPSErrors: true,
    viewport: { width: 800, height: 600 },
    args: [
      '--use-fake-ui-for-media-stream',
      '--use-fake-device-for-media-stream',
      `--use-file-for-fake-video-capture=${join(work, 'markers.y4m')}`,
      ...CHROMIUM_ARGS,
    ],
  });
  page = context.pages()[0] ?? (await context.newPage());
  await page.goto(hub.joinUrl('r0c0', hub.url));
}, 300_000);

afterAll(async () => {
  await context?.close();
  robot?.close();
  await hub?.dispose();
  rmSync(work, { recursive: true, force: true });
});

type Hooks = {
  deviceId: string;
  capture: { width: number; height: number } | null;
  calibrationImports: ({ ok: true; format: string } | { ok: false; message: string })[];
};
const hooks = () => page.evaluate(() => (globalThis as unknown as { __roundel: Hooks }).__roundel) as Promise<Hooks>;

async function importFile(name: string, text: string): Promise<Hooks['calibrationImports'][number]> {
  const before = (await hooks()).calibrationImports.length;
  await page.setInputFiles('#cal-file', { name, mimeType: 'application/octet-stream', buffer: Buffer.from(text) });
  return until(`the import of ${name}`, async () => (await hooks()).calibrationImports[before]);
}

async function hubCalibration(): Promise<Record<string, unknown> | undefined> {
  const deviceId = (await hooks()).deviceId;
  const cfg = await getJson<Record<string, unknown>>(`${hub.url}/api/config?token=${hub.adminToken}`, hub.caCert);
  return (cfg.calibrations as Record<string, Record<string, Record<string, unknown>>>)[deviceId]?.[`${W}x${H}`];
}

/** Median over the last second of poses of each marker's world error (m), matched to the nearest truth. */
async function trackingErrors(): Promise<number[]> {
  const truth = MARKERS.map((p) =>
    [0, 1, 2].map(
      (i) =>
        worldFromCamera.R[i * 3] * p[0] + worldFromCamera.R[i * 3 + 1] * p[1] + worldFromCamera.R[i * 3 + 2] * p[2] + worldFromCamera.t[i],
    ),
  );
  const from = robot.messages.length;
  await sleep(1500);
  const per: number[][] = MARKERS.map(() => []);
  for (const m of robot.messages.slice(from) as Msg[]) {
    if (m.type !== 'poses') continue;
    for (const t of m.targets as { position: number[] }[]) {
      const e = truth.map((q) => Math.hypot(t.position[0] - q[0], t.position[1] - q[1], t.position[2] - q[2]));
      const k = e.indexOf(Math.min(...e));
      per[k].push(e[k]);
    }
  }
  return per.map((xs) => (xs.length ? [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)] : Infinity));
}

describe('calibration files imported on the camera page', () => {
  test('the phone streams and tracks with the default lens first', async () => {
    await until('the camera capture', async () => (await hooks()).capture);
    expect((await hooks()).capture).toMatchObject({ width: W, height: H });
    await until('poses at the robot', () => robot.messages.some((m) => m.type === 'poses'), 20_000);
    const e = await trackingErrors();
    console.log(`uncalibrated (default lens): median world error per marker ${e.map((x) => `${(x * 1000).toFixed(1)} mm`).join(', ')}`);
    expect(Math.max(...e)).toBeGreaterThan(0.03);
  });

  test('OpenCV YAML, OpenCV XML, ROS camera_info and 11-key JSON imports each reach the hub with their numbers; a wrong file is refused by name', async () => {
    const files: [string, string, CameraModel][] = [
      ['lab.yaml', opencvYaml({ ...LENS, fx: 561.25 }), { ...LENS, fx: 561.25 }],
      ['lab.xml', opencvXml({ ...LENS, fy: 559.75 }), { ...LENS, fy: 559.75 }],
      // The plain 11-key form `npm run detect -- --calib` reads.
      ['eleven.json', JSON.stringify({ ...LENS, fx: 560.75 }), { ...LENS, fx: 560.75 }],
      ['ost.yaml', rosYaml({ ...LENS, cx: 321.5 }), { ...LENS, cx: 321.5 }],
    ];
    for (const [name, text, expected] of files) {
      const r = await importFile(name, text);
      expect(r, name).toMatchObject({ ok: true, format: readCalibrationFile(text).format });
      const held = await until(`the hub holding ${name}`, async () => {
        const c = await hubCalibration();
        return c && JSON.stringify(cameraOf(c)) === JSON.stringify(cameraOf(expected as unknown as Record<string, unknown>)) ? c : null;
      });
      console.log(`${name}: hub holds fx ${held.fx} fy ${held.fy} cx ${held.cx} rms ${held.rms} views ${held.views}`);
    }
    const wrong = await importFile('other.yaml', rosYaml({ ...LENS, width: 1280, height: 720, cx: 640, cy: 360 }));
    expect(wrong).toEqual({
      ok: false,
      message:
        "calibration: no entry for the stream's 640x480 (it is for 1280x720); calibrate at this resolution or stream at one the file has",
    });
    expect(await page.textContent('#notice')).toContain('no entry for the stream');
    expect(cameraOf((await hubCalibration())!)).toEqual(cameraOf({ ...LENS, cx: 321.5 } as unknown as Record<string, unknown>));
  });

  test('the file `npm run calibrate` wrote: imported, held by the hub, and the phone tracks with it', async () => {
    const text = readFileSync(cliFile, 'utf8');
    const cli = readCalibrationFile(text).entries[0];
    const r = await importFile('phone-calibration.json', text);
    expect(r).toMatchObject({ ok: true, format: 'json' });
    const held = await until('the hub holding the CLI calibration', async () => {
      const c = await hubCalibration();
      return c && c.fx === cli.fx && c.k1 === cli.k1 ? c : null;
    });
    expect(cameraOf(held)).toEqual(cameraOf(cli as unknown as Record<string, unknown>));
    expect(held.rms).toBe(cli.rms);
    expect(held.views).toBe((cli.views as unknown[]).length);
    await sleep(500);
    const e = await trackingErrors();
    console.log(
      `calibrate CLI: fx ${cli.fx.toFixed(2)} (true ${LENS.fx}), k1 ${cli.k1.toFixed(4)} (true ${LENS.k1}), RMS ${cli.rms?.toFixed(3)} px; median world error per marker ${e.map((x) => `${(x * 1000).toFixed(1)} mm`).join(', ')}`,
    );
    expect(Math.max(...e)).toBeLessThan(0.01);
    // And the same calibration exported by the hub for the dashboard, in ROS form, reads back to the same camera.
    const deviceId = (await hooks()).deviceId;
    const ros = await new Promise<string>((resolve, reject) => {
      https
        .get(
          `${hub.url}/api/calibrations/${encodeURIComponent(deviceId)}?format=ros-yaml&resolution=${W}x${H}&token=${hub.adminToken}`,
          hub.caCert ? { ca: hub.caCert } : { rejectUnauthorized: false },
          (res) => {
            let body = '';
            res.on('data', (c) => (body += c));
            res.on('end', () => (res.statusCode === 200 ? resolve(body) : reject(new Error(`HTTP ${res.statusCode}: ${body}`))));
          },
        )
        .on('error', reject);
    });
    expect(cameraOf(readCalibrationFile(ros).entries[0] as unknown as Record<string, unknown>)).toEqual(
      cameraOf(cli as unknown as Record<string, unknown>),
    );
    expect(writeCalibrationFile(readCalibrationFile(ros).entries, 'ros-yaml')).toBe(ros);
  });

  test('the camera page exports its calibration in every format, and each reads back to the same camera', async () => {
    const cli = readCalibrationFile(readFileSync(cliFile, 'utf8')).entries[0];
    await page.click('#menu-button');
    for (const [format, suffix] of [
      ['json', '.json'],
      ['opencv-yaml', '.opencv.yaml'],
      ['opencv-xml', '.opencv.xml'],
      ['ros-yaml', '.ros.yaml'],
    ] as const) {
      await page.selectOption('#cal-export-format', format);
      const [download] = await Promise.all([page.waitForEvent('download'), page.click('#cal-export')]);
      expect(download.suggestedFilename()).toBe(`roundel-calibration-${W}x${H}${suffix}`);
      const path = join(work, `export${suffix}`);
      await download.saveAs(path);
      const back = readCalibrationFile(readFileSync(path, 'utf8'));
      expect(back.format).toBe(format);
      expect(cameraOf(back.entries[0] as unknown as Record<string, unknown>), format).toEqual(
        cameraOf(cli as unknown as Record<string, unknown>),
      );
    }
    await page.click('#menu-close');
  });
});
