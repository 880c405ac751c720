/** Small server-rendered HTML pages: the hub's index, the certificate trust steps and placeholders for unbuilt apps. */

export function escapeHtml(s: string): string {
  return s.replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' })[c] as string);
}

function page(title: string, body: string): string {
  return `<!doctype html>
<html lang="en"><head><meta charset="utf-8"><meta name="viewport" content="width=device-width, initial-scale=1">
<title>${escapeHtml(title)}</title>
<style>body{font:16px/1.5 system-ui,sans-serif;max-width:46rem;margin:2rem auto;padding:0 1rem;color:#222}
code,pre{background:#f3f3f3;padding:.1em .3em;border-radius:3px}h2{margin-top:2rem}li{margin:.3em 0}</style>
</head><body>
${body}
</body></html>
`;
}

export function indexPage(info: { publicFiles: string[]; cameraBuilt: boolean; dashboardBuilt: boolean }): string {
  const files = info.publicFiles.length
    ? `<ul>${info.publicFiles.map((f) => `<li><a href="/${encodeURI(f)}">${escapeHtml(f)}</a></li>`).join('')}</ul>`
    : '<p>(public/ is empty)</p>';
  return page(
    'Roundel hub',
    `<h1>Roundel hub</h1>
<ul>
<li><a href="/dashboard/">Dashboard</a>${info.dashboardBuilt ? '' : ' (not built yet)'} — open it with the admin URL printed in the hub's terminal.</li>
<li><a href="/camera/">Camera</a>${info.cameraBuilt ? '' : ' (not built yet)'} — phones open it from a join QR code.</li>
<li><a href="/trust">Trust this hub</a> — install the local certificate authority once per phone or computer.</li>
<li><a href="/ca.crt">ca.crt</a> — the certificate authority itself.</li>
</ul>
<h2>Printable files</h2>
${files}`,
  );
}

export function placeholderPage(app: 'camera' | 'dashboard', distDir: string, present: string[]): string {
  const list = present.length
    ? `<ul>${present.map((f) => `<li><code>${escapeHtml(f)}</code></li>`).join('')}</ul>`
    : '<p>Nothing there yet.</p>';
  return page(
    `Roundel ${app} — not built`,
    `<h1>The ${app} app is not built</h1>
<p>The hub serves <code>${escapeHtml(distDir)}</code> at <code>/${app}/</code>, and that folder does not exist or has no <code>index.html</code>.
Build it with <code>npm run build -w apps/${app}</code> (or start the hub with <code>npm start</code>, which builds what it serves).</p>
<p>What is in <code>apps/${app}/</code> now:</p>
${list}
<p><a href="/">Back to the hub</a></p>`,
  );
}

export function trustPage(caFingerprint: string | null): string {
  if (caFingerprint === null) {
    return page(
      'Trust the Roundel hub',
      `<h1>Trust the Roundel hub</h1>
<p>This hub runs with a certificate you supplied (<code>--cert</code>/<code>--key</code>), so there is no local CA to install.
Trust that certificate's issuer the way your organisation does.</p>`,
    );
  }
  return page(
    'Trust the Roundel hub',
    `<h1>Trust the Roundel hub</h1>
<p>The hub made its own small certificate authority (CA) and signed its HTTPS certificate with it. Until a device trusts
the CA, the browser warns about the connection; the camera page still works after you accept the warning, but it cannot be
installed as an app or work offline. Install the CA once per device:</p>
<p><a href="/ca.crt"><strong>Download ca.crt</strong></a> — SHA-256 fingerprint <code>${escapeHtml(caFingerprint)}</code>.
Check that the fingerprint your device shows matches this one.</p>

<h2>Android</h2>
<ol>
<li>Tap <a href="/ca.crt">ca.crt</a>; it is saved to Downloads.</li>
<li>Settings → Security &amp; privacy → More security settings → Encryption &amp; credentials → Install a certificate → <strong>CA certificate</strong> → Install anyway, then pick <code>ca.crt</code>.
(On some phones: Settings → Security → Install from storage.)</li>
<li>Chrome uses the user CA store: reopen the hub's page. To remove it later: Encryption &amp; credentials → Trusted credentials → User.</li>
</ol>

<h2>iOS / iPadOS</h2>
<ol>
<li>Open <a href="/ca.crt">ca.crt</a> in <strong>Safari</strong> and allow the download of the configuration profile.</li>
<li>Settings → General → VPN &amp; Device Management → <em>Roundel local CA</em> → Install (enter the passcode).</li>
<li>Then enable full trust: Settings → General → About → <strong>Certificate Trust Settings</strong> → switch on <em>Roundel local CA</em>. Without this step Safari still warns.</li>
</ol>

<h2>macOS</h2>
<ol>
<li>Download <a href="/ca.crt">ca.crt</a> and double-click it; Keychain Access adds it to the <em>login</em> keychain.</li>
<li>Double-click <em>Roundel local CA</em> → Trust → “When using this certificate: <strong>Always Trust</strong>”, close and confirm with your password.</li>
<li>Or in a terminal: <code>sudo security add-trusted-cert -d -r trustRoot -k /Library/Keychains/System.keychain ca.crt</code></li>
</ol>

<h2>Windows</h2>
<ol>
<li>Download <a href="/ca.crt">ca.crt</a>, double-click → Install Certificate → Current User → “Place all certificates in the following store” →
<strong>Trusted Root Certification Authorities</strong> → Finish, and accept the security warning.</li>
<li>Or in an administrator PowerShell: <code>Import-Certificate -FilePath ca.crt -CertStoreLocation Cert:\\LocalMachine\\Root</code></li>
<li>Restart the browser. Firefox: Settings → Privacy &amp; Security → Certificates → View Certificates → Authorities → Import.</li>
</ol>

<h2>Linux</h2>
<ol>
<li>Debian/Ubuntu: <code>sudo cp ca.crt /usr/local/share/ca-certificates/roundel.crt &amp;&amp; sudo update-ca-certificates</code></li>
<li>Fedora/Arch: <code>sudo trust anchor --store ca.crt</code></li>
<li>Chrome/Chromium keep their own store: <code>certutil -d sql:$HOME/.pki/nssdb -A -t "C,," -n "Roundel local CA" -i ca.crt</code>
(package <code>libnss3-tools</code>), or Settings → Privacy and security → Security → Manage certificates → Authorities → Import.
Firefox: Settings → Certificates → View Certificates → Authorities → Import.</li>
</ol>
<p>The CA stays valid for ten years and is kept in the hub's data directory (<code>certs/ca.crt</code>); deleting it makes every device trust a new one.</p>`,
  );
}
