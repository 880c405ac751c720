// npm run sim -- --hub wss://127.0.0.1:8443 --token TOKEN --rows 1 --cols 3 --targets 2
// Plays virtual cameras against a running hub over real WebSockets (self-signed certificates accepted on loopback).
import { parseArgs } from 'node:util';
import { PROTOCOL_VERSION, type SetGrid } from '@roundel/protocol';
import WebSocket from 'ws';
import { figureEightPath, lineCrossingPath, type Path, randomWalkPath } from './paths.ts';
import { SimWorld } from './sim-world.ts';
import { hubWsUrl, playRealtime, WsCamera } from './ws-camera.ts';

const HELP = `Usage: npm run sim -- --hub URL --token TOKEN [options]

  --hub URL         hub address, e.g. wss://127.0.0.1:8443 (path /ws is added)   (required)
  --token TOKEN     a join token ('any' join token or a slot's) or the admin token  (required)
  --rows N          grid rows (default 1)
  --cols N          grid columns (default 3)
  --targets N       moving targets (default 1)
  --path KIND       line | eight | walk | mixed (default mixed: line, eight, walk, line, …)
  --speed MPS       target speed, m/s (default 0.5)
  --spacing X,Y     camera spacing, m (default 2.2,1.6)
  --height M        camera height, m (default 2)
  --fps N           frames per second (default 30)
  --duration S      stop after S seconds (default: run until Ctrl-C)
  --set-grid        first send setGrid with this grid (needs the admin token)
  --ids             targets carry marker ids 0, 1, …
  --quiet           no per-command log
`;

function num(name: string, v: string | undefined, def: number, min: number, max: number, integer = false): number {
  if (v === undefined) return def;
  const n = Number(v);
  if (!Number.isFinite(n) || n < min || n > max || (integer && !Number.isInteger(n)))
    throw new Error(`--${name} must be ${integer ? 'an integer' : 'a number'} from ${min} to ${max}, got ${JSON.stringify(v)}`);
  return n;
}

async function setGrid(url: string, token: string, grid: SetGrid['grid']): Promise<void> {
  await new Promise<void>((resolve, reject) => {
    const ws = new WebSocket(hubWsUrl(url), { rejectUnauthorized: false });
    ws.on('open', () => ws.send(JSON.stringify({ type: 'hello', protocolVersion: PROTOCOL_VERSION, role: 'dashboard', token })));
    ws.on('message', (data) => {
      const m = JSON.parse(String(data));
      if (m.type === 'welcome') ws.send(JSON.stringify({ type: 'setGrid', requestId: 'sim', grid } satisfies SetGrid));
      else if (m.type === 'ack' && m.requestId === 'sim') {
        ws.close();
        resolve();
      } else if (m.type === 'error') {
        ws.close();
        reject(new Error(`setGrid refused: ${m.code}: ${m.message}`));
      }
    });
    ws.on('error', reject);
  });
}

async function main(): Promise<void> {
  const { values } = parseArgs({
    options: {
      hub: { type: 'string' },
      token: { type: 'string' },
      rows: { type: 'string' },
      cols: { type: 'string' },
      targets: { type: 'string' },
      path: { type: 'string' },
      speed: { type: 'string' },
      spacing: { type: 'string' },
      height: { type: 'string' },
      fps: { type: 'string' },
      duration: { type: 'string' },
      'set-grid': { type: 'boolean' },
      ids: { type: 'boolean' },
      quiet: { type: 'boolean' },
      help: { type: 'boolean', short: 'h' },
    },
  });
  if (values.help) {
    process.stdout.write(HELP);
    return;
  }
  if (!values.hub || !values.token) throw new Error('--hub and --token are required (see --help)');
  const rows = num('rows', values.rows, 1, 1, 32, true);
  const cols = num('cols', values.cols, 3, 1, 32, true);
  const nTargets = num('targets', values.targets, 1, 0, 1000, true);
  const speed = num('speed', values.speed, 0.5, 0.01, 20);
  const height = num('height', values.height, 2, 0.2, 100);
  const fps = num('fps', values.fps, 30, 1, 240);
  const duration = values.duration === undefined ? Infinity : num('duration', values.duration, 0, 0.1, 1e7);
  const spacing = (values.spacing ?? '2.2,1.6').split(',').map(Number) as [number, number];
  if (spacing.length !== 2 || !spacing.every((x) => Number.isFinite(x) && x > 0))
    throw new Error(`--spacing must be X,Y in metres, got ${values.spacing}`);
  const kind = values.path ?? 'mixed';
  if (!['line', 'eight', 'walk', 'mixed'].includes(kind)) throw new Error(`--path must be line, eight, walk or mixed, got ${kind}`);

  const maxX = (cols - 1) * spacing[0],
    minY = -(rows - 1) * spacing[1];
  const paths: Path[] = [];
  for (let i = 0; i < nTargets; i++) {
    const k = kind === 'mixed' ? (['line', 'eight', 'walk'] as const)[i % 3] : kind;
    const row = i % rows;
    const y = -row * spacing[1] + 0.3 * ((i % 3) - 1);
    if (k === 'line') paths.push(lineCrossingPath([0, y], [maxX, y], speed));
    else if (k === 'eight')
      paths.push(
        figureEightPath([maxX / 2, minY / 2], Math.max(maxX / 2, 0.5), Math.max(-minY / 2, 0.5), (4 * Math.max(maxX, 1)) / speed, i),
      );
    else paths.push(randomWalkPath(i + 1, { minX: -0.8, maxX: maxX + 0.8, minY: minY - 0.6, maxY: 0.6 }, speed));
  }
  const world = new SimWorld({
    rows,
    cols,
    spacingM: spacing,
    heightM: height,
    fps,
    targets: paths.map((path, i) => (values.ids ? { path, id: i } : { path })),
    startTimeMs: Date.now(),
  });
  if (values['set-grid']) await setGrid(values.hub, values.token, world.grid());

  const log = values.quiet ? undefined : (l: string) => console.log(`${new Date().toISOString().slice(11, 23)} ${l}`);
  const cams = world.cameras.map((c) => new WsCamera(world, c, { url: values.hub!, token: values.token!, log }));
  await Promise.all(cams.map((c) => c.connect()));
  console.log(`sim: ${cams.length} cameras (${rows} × ${cols}) and ${nTargets} target(s) connected to ${hubWsUrl(values.hub)}`);

  const t0 = Date.now();
  let stop = false;
  process.on('SIGINT', () => {
    stop = true;
  });
  try {
    await playRealtime(world, cams, duration * 1000, () => stop);
  } catch (e) {
    console.error((e as Error).message);
    process.exitCode = 1;
  }
  for (const c of cams) c.close();
  const paused = world.cameras.filter((c) => c.paused).map((c) => c.slotId);
  console.log(
    `sim: done after ${((Date.now() - t0) / 1000).toFixed(1)} s; ${cams.reduce((a, c) => a + c.sent, 0)} messages sent; paused now: ${paused.join(', ') || 'none'}`,
  );
}

main().catch((e: Error) => {
  console.error(`sim: ${e.message}`);
  process.exit(1);
});
