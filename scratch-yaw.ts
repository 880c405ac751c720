import { runPasses } from './server/src/coord/passes-harness.ts';
const cells: [number, number, number][] = [[1.2, 0.2, 0], [1.2, 0.5, 67], [1.2, 0.5, 150], [1.5, 0.5, 150], [1.5, 1, 67], [1.5, 1, 150], [2, 1, 67], [4, 1.5, 150]];
for (const [ov, v, lag] of cells) for (const id of [undefined]) {
  const t0 = Date.now();
  const r = runPasses({ overlapDiameters: ov, speedMps: v, lagsMs: { r0c1: lag }, seed: 3, markerId: id });
  const c = r.result.cameras.map((c) => `${c.slot} ±${c.yawStdDeg.toFixed(3)}° ±${(c.posStdM * 1000).toFixed(1)}mm ±${c.lagStdMs.toFixed(1)}ms`).join(', ');
  const e = r.errors.map((e) => `${e.yawDeg.toFixed(3)}° ${(e.posM * 1000).toFixed(1)}mm ${e.lagMs.toFixed(1)}ms`).join(' | ');
  console.log(`ov ${ov} v ${v} lag ${lag} ${id === undefined ? 'plain' : 'coded'}: passes ${r.passesToRegister} jit ${r.result.timeJitterMs.toFixed(2)} f ${r.result.acrossFactor.toFixed(3)} world ${(r.all.median * 1000).toFixed(2)}/${(r.all.p99 * 1000).toFixed(2)} | ${c} | err ${e} | ${Date.now() - t0} ms ${r.passesToRegister ? '' : r.refusals[0]?.slice(0, 150)}`);
}
