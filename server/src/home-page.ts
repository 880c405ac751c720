// The hub's first page: what to print (at the hub's marker diameters and ID code), how to calibrate, where to place
// the phones, and the links a new user needs (dashboard, trust page, camera, Foxglove and rosbridge endpoints).
import { escapeHtml } from './pages.ts';
import type { SheetDefaults } from './sheets-route.ts';

export interface HomePageInfo {
  sheets: SheetDefaults;
  cameraBuilt: boolean;
  dashboardBuilt: boolean;
  /** Extra files in public/. */
  publicFiles: string[];
}

const mm = (m: number) => `${+(m * 1000).toFixed(1)} mm`;

/** The calibration grid's spacing on US Letter: the default 20 mm grid fits A4 only. */
const LETTER_SPACING_M = 0.018;

export function homePage(info: HomePageInfo): string {
  const s = info.sheets;
  const rings = `outer=${s.outerDiameterM}&amp;inner=${s.innerDiameterM}`;
  const ids = `${rings}&amp;bits=${s.idBits}&amp;hamming=${s.idMinHamming}`;
  const link = (href: string, text: string) => `<a href="${href}">${text}</a>`;
  const extra = info.publicFiles.length
    ? `<h2>Other files</h2><ul>${info.publicFiles.map((f) => `<li><a href="/${encodeURI(f)}">${escapeHtml(f)}</a></li>`).join('')}</ul>`
    : '';
  return `<!doctype html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>Roundel hub</title>
<style>body{font:16px/1.5 system-ui,sans-serif;max-width:48rem;margin:2rem auto;padding:0 1rem;color:#222}
code{background:#f3f3f3;padding:.1em .3em;border-radius:3px}h2{margin-top:2rem}li{margin:.35em 0}ol.steps>li{margin:.8em 0}</style>
</head><body>
<h1>Roundel hub</h1>
<p>Robots wear printed ring markers; phones on the ceiling or on stands see them and this hub turns what they see into
positions in one world frame.</p>

<h2>Start in three steps</h2>
<ol class="steps">
<li id="step-print"><strong>Print.</strong> Print at 100 % (no “fit to page”) and check the 100 mm scale bar on the sheet.
<ul>
<li>Markers, outer ${mm(s.outerDiameterM)} / inner ${mm(s.innerDiameterM)} (the hub's settings):
${link(`/sheets/markers-a4.pdf?${rings}`, 'A4')} · ${link(`/sheets/markers-letter.pdf?${rings}`, 'Letter')}</li>
<li>Coded markers (each with its own ID, ${s.idBits}-bit code, Hamming distance ${s.idMinHamming}):
${link(`/sheets/ids-a4.pdf?${ids}`, 'A4')} · ${link(`/sheets/ids-letter.pdf?${ids}`, 'Letter')}</li>
<li>Calibration sheet (circle grid): ${link('/sheets/calibration-a4.pdf', 'A4')} · ${link(`/sheets/calibration-letter.pdf?spacing=${LETTER_SPACING_M}`, 'Letter')}</li>
</ul></li>
<li id="step-calibrate"><strong>Calibrate each phone.</strong> Open the camera page on the phone (scan its QR code on the dashboard),
choose <em>Calibrate this camera</em> and move the calibration sheet in front of it until it says done. A calibration made
elsewhere (<code>npm run calibrate</code>, OpenCV YAML/XML, ROS <code>camera_info</code>) can be loaded with <em>Import calibration…</em>.</li>
<li id="step-place"><strong>Place the phones.</strong> Mount them looking down over the area, neighbours overlapping, then register them
on the ${link('/dashboard/', 'dashboard')} (Setup → join QR codes, then wave a marker through the overlaps). The robots' positions appear on its map.</li>
</ol>

<h2>Links</h2>
<ul>
<li>${link('/dashboard/', 'Dashboard')}${info.dashboardBuilt ? '' : ' (not built yet)'} — open it with the admin URL printed in the hub's terminal.</li>
<li>${link('/trust', 'Trust this hub')} — install the hub's certificate authority once per phone or computer (${link('/ca.crt', 'ca.crt')}).</li>
<li>${link('/camera/', 'Camera page')}${info.cameraBuilt ? '' : ' (not built yet)'} — phones open it from a join QR code.</li>
<li>Foxglove: connect to <code>wss://&lt;this host&gt;/foxglove?token=&lt;read token&gt;</code> (Foxglove WebSocket); rosbridge clients
(roslib, roslibpy) to <code>wss://&lt;this host&gt;/rosbridge?token=&lt;read token&gt;</code>. The read token is printed in the hub's terminal.</li>
</ul>
${extra}
</body></html>
`;
}
