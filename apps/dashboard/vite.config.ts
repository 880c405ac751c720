// Builds the laptop dashboard into dist/, served by the hub at /dashboard/. Imports no workspace TS source (Vite cannot load it here).
import { defineConfig } from 'vite';

/** Hub that `npm run dev` proxies /ws, /trust, /ca.crt and /api to (start it with `npm start` at the root). */
const hub = process.env.ROUNDEL_HUB ?? 'https://127.0.0.1:8443';

export default defineConfig({
  base: '/dashboard/',
  build: { outDir: 'dist', emptyOutDir: true, target: 'es2022' },
  server: {
    proxy: {
      '/ws': { target: hub, ws: true, secure: false },
      '/trust': { target: hub, secure: false },
      '/ca.crt': { target: hub, secure: false },
      '/api': { target: hub, secure: false },
    },
  },
});
