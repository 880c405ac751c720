// npm run sim:sweep [-- --lags 0,67,150 --overlaps 1.2,1.5,2,4 --speeds 0.2,0.5,1,1.5 --seeds 1 --grid --coded]
// Registration from the robot's own passes in the simulator (server/src/coord/passes-harness.ts): a 1 × 3 line (or
// 2 × 2 grid) 2 m up, placed by tape (up to 1.5°, 5 cm), the middle phone (r0c1) late; one robot drives end to end
// through every overlap under the hand-off policy. Prints, per lag × overlap × speed: passes needed before the
// registration said ready (by its own predicted uncertainty), its errors against the true placement and lag, and the
// world error of the next pass (median / p99 over every camera, and under the late camera).
import { parseArgs } from 'node:util';
import { runPasses } from '../coord/passes-harness.ts';

const { values } = parseArgs({
  options: {
    lags: { type: 'string' },
    overlaps: { type: 'string' },
    speeds: { type: 'string' },
    seeds: { type: 'string' },
    grid: { type: 'boolean' },
    coded: { type: 'boolean' },
    help: { type: 'boolean', short: 'h' },
  },
});
if (values.help) {
  console.log(
    "Usage: npm run sim:sweep -- [--lags 0,67,150] [--overlaps 1.2,1.5,2,4] [--speeds 0.2,0.5,1,1.5] [--seeds 1] [--grid] [--coded]\n  --coded: the robots carry coded markers (their headings tie the cameras' yaws)",
  );
  process.exit(0);
}
const list = (name: string, v: string | undefined, def: number[], min: number, max: number): number[] => {
  if (v === undefined) return def;
  const xs = v.split(',').map(Number);
  for (const x of xs)
    if (!Number.isFinite(x) || x < min || x > max) {
      console.error(`sim:sweep: --${name} must be numbers from ${min} to ${max} separated by commas, got ${JSON.stringify(v)}`);
      process.exit(1);
    }
  return xs;
};
const lags = list('lags', values.lags, [0, 67, 150], 0, 500);
const overlaps = list('overlaps', values.overlaps, [1.2, 1.5, 2, 4], 1, 10);
const speeds = list('speeds', values.speeds, [0.2, 0.5, 1, 1.5], 0.05, 3);
const seeds = list('seeds', values.seeds, [1], 1, 1e6);
const grid = values.grid ?? false;
const coded = values.coded ?? false;
const mm = (x: number) => (Number.isFinite(x) ? (x * 1000).toFixed(1) : '–');
console.log(
  `${grid ? '2 × 2 grid, two passes per row' : '1 × 3 line'}, 2 m up, tape errors up to 1.5° / 5 cm, r0c1 late; ${coded ? 'coded markers' : 'plain roundels'}; geometry noise model, 30 fps; ${seeds.length} seed(s) per cell`,
);
console.log(
  '| r0c1 lag, ms | overlap, marker diameters | speed, m/s | passes to register | worst yaw error, ° | worst position error, mm | worst lag error, ms | world error median / p99, mm | under r0c1, median / p99, mm | track ids | largest gap, frames |',
);
console.log('|---|---|---|---|---|---|---|---|---|---|---|');
for (const lag of lags)
  for (const ov of overlaps)
    for (const v of speeds)
      for (const seed of seeds) {
        const r = runPasses({
          rows: grid ? 2 : 1,
          cols: grid ? 2 : 3,
          overlapDiameters: ov,
          speedMps: v,
          lagsMs: { r0c1: lag },
          seed,
          ...(coded ? { markerId: 1 } : {}),
        });
        const yaw = Math.max(...r.errors.map((e) => Math.abs(e.yawDeg))),
          pos = Math.max(...r.errors.map((e) => e.posM));
        const lagErr = Math.max(...r.errors.map((e) => Math.abs(e.lagMs)));
        const w = r.world.r0c1;
        const reg = r.passesToRegister !== null;
        console.log(
          `| ${lag} | ${ov} | ${v} | ${reg ? r.passesToRegister : `not in 6 (${r.refusals[0]?.slice(0, 80) ?? ''})`} | ${reg ? yaw.toFixed(3) : '–'} | ${reg ? mm(pos) : '–'} | ${reg ? lagErr.toFixed(1) : '–'} | ${mm(r.all.median)} / ${mm(r.all.p99)}${reg ? '' : ' (grid)'} | ${w ? `${mm(w.median)} / ${mm(w.p99)}` : '–'} | ${r.trackIds.length} | ${r.gapFrames} |`,
        );
      }
