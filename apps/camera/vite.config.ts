// Builds the phone app into dist/, served by the hub at /camera/. Imports no workspace TS source (Vite cannot load it here).
import { defineConfig } from 'vite';
import { fileURLToPath } from 'node:url';
import { VitePWA } from 'vite-plugin-pwa';

/** Hub that `npm run dev` proxies /ws, /trust and /api to (start it with `npm start` at the root). */
const hub = process.env.ROUNDEL_HUB ?? 'https://127.0.0.1:8443';

export default defineConfig({
  base: '/camera/',
  build: {
    outDir: 'dist',
    emptyOutDir: true,
    target: 'es2022',
    // Never inline the detector wasm as a data: URL; instantiateStreaming needs a real fetch with application/wasm.
    assetsInlineLimit: (file) => (file.endsWith('.wasm') ? false : undefined),
  },
  worker: { format: 'es' },
  resolve: {
    // opencv.js (11 MB UMD) is loaded by the calibration worker as a classic script from its asset URL
    // (calibration-screen.ts imports it with ?url); the package's own dynamic import of it gets this stub instead
    alias: [{ find: /^@techstark\/opencv-js$/, replacement: fileURLToPath(new URL('./src/worker/opencv-global.ts', import.meta.url)) }],
  },
  server: {
    proxy: {
      '/ws': { target: hub, ws: true, secure: false },
      '/trust': { target: hub, secure: false },
      '/api': { target: hub, secure: false },
    },
  },
  plugins: [
    VitePWA({
      registerType: 'autoUpdate',
      injectRegister: false,
      manifest: {
        name: 'Roundel camera',
        short_name: 'Roundel',
        description: 'Turns this phone into a Roundel marker-tracking camera.',
        start_url: '/camera/',
        scope: '/camera/',
        display: 'fullscreen',
        orientation: 'landscape',
        background_color: '#101418',
        theme_color: '#101418',
        icons: [{ src: 'icon.svg', sizes: 'any', type: 'image/svg+xml', purpose: 'any' }],
      },
      workbox: {
        globPatterns: ['**/*.{js,css,html,wasm,svg,webmanifest}'],
        maximumFileSizeToCacheInBytes: 16 * 1024 * 1024,
        navigateFallback: '/camera/index.html',
        navigateFallbackAllowlist: [/^\/camera\//],
      },
    }),
  ],
});
