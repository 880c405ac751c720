import QRCode from 'qrcode';
import { createHub } from './hub/hub.ts';
import { helpText, parseCli } from './options.ts';

/** `npm start`: parse flags and environment, start the hub, print where to find it. */
async function main(): Promise<void> {
  let cli;
  try {
    cli = parseCli(process.argv.slice(2));
  } catch (err) {
    process.stderr.write(`roundel: ${(err as Error).message}\n(run with --help for the list of options)\n`);
    process.exit(2);
  }
  if (cli.help) {
    process.stdout.write(helpText());
    return;
  }
  let hub;
  try {
    hub = await createHub(cli.hub);
  } catch (err) {
    process.stderr.write(`roundel: ${(err as Error).message}\n`);
    process.exit(1);
  }
  const out: string[] = ['', 'Roundel hub is running.', ''];
  out.push('Open on this network:');
  for (const u of hub.lanUrls) out.push(`  ${u}/`);
  out.push('', 'Dashboard (admin — keep this URL private):', `  ${hub.adminUrl()}`);
  if (hub.caCert) out.push('', `Trust the hub's certificate on each phone once: ${hub.lanUrls[0]}/trust`);
  out.push(
    `Robots / ROS: ${hub.lanUrls[0].replace(/^http/, 'ws')}/rosbridge?token=${hub.readToken}`,
    `Foxglove: ${hub.lanUrls[0].replace(/^http/, 'ws')}/foxglove?token=${hub.readToken} (layout: docs/foxglove-layout.json)`,
    `Data directory: ${hub.dataDir}`,
    '',
  );
  process.stdout.write(out.join('\n') + '\n');
  if (cli.qr) {
    process.stdout.write('Scan to open the dashboard:\n');
    process.stdout.write(await QRCode.toString(hub.adminUrl(), { type: 'terminal', small: true }));
  }
  let stopping = false;
  const stop = (signal: string) => {
    if (stopping) process.exit(1);
    stopping = true;
    process.stderr.write(`\nroundel: ${signal}, closing\n`);
    hub.close().then(
      () => process.exit(0),
      () => process.exit(1),
    );
  };
  process.on('SIGINT', () => stop('SIGINT'));
  process.on('SIGTERM', () => stop('SIGTERM'));
}

main().catch((err) => {
  process.stderr.write(`roundel: ${(err as Error).stack ?? String(err)}\n`);
  process.exit(1);
});
