// What the phone keeps across reloads: its device id, the last join, its calibrations and its settings.
import { Calibration, CameraSettings, type Calibration as CalibrationT, type CameraSettings as CameraSettingsT } from '@roundel/protocol';

const KEY = {
  deviceId: 'roundel.deviceId',
  deviceSecret: 'roundel.deviceSecret',
  join: 'roundel.join',
  settings: 'roundel.settings',
  resolution: 'roundel.resolution',
  calibration: (w: number, h: number) => `roundel.calibration.${w}x${h}`,
};

function read(key: string): unknown {
  try {
    const t = localStorage.getItem(key);
    return t === null ? null : JSON.parse(t);
  } catch {
    return null;
  }
}

function write(key: string, v: unknown): void {
  try {
    localStorage.setItem(key, JSON.stringify(v));
  } catch {
    // private mode or full storage: keep working without persistence
  }
}

function randomId(): string {
  if (typeof crypto.randomUUID === 'function') return crypto.randomUUID();
  const b = crypto.getRandomValues(new Uint8Array(16));
  return Array.from(b, (x) => x.toString(16).padStart(2, '0')).join('');
}

/** Stable per-browser device id, so a reconnect gets this phone's slot and calibration back. */
export function deviceId(): string {
  const v = read(KEY.deviceId);
  if (typeof v === 'string' && v.length > 0 && v.length <= 128) return v;
  const id = `cam-${randomId()}`;
  write(KEY.deviceId, id);
  return id;
}

/** The secret the hub gave this device id at its first join; sent in every hello to prove the id is this phone's. */
export function deviceSecret(): string | null {
  const v = read(KEY.deviceSecret);
  return typeof v === 'string' && /^[A-Za-z0-9_-]{16,128}$/.test(v) ? v : null;
}
export const saveDeviceSecret = (secret: string) => write(KEY.deviceSecret, secret);

export interface JoinInfo {
  token: string;
  slot?: string;
  wsUrl: string;
  hubLabel: string;
}

export function lastJoin(): JoinInfo | null {
  const v = read(KEY.join) as JoinInfo | null;
  return v && typeof v.token === 'string' && typeof v.wsUrl === 'string' ? v : null;
}
export const saveJoin = (j: JoinInfo) => write(KEY.join, j);

export function savedSettings(): CameraSettingsT | null {
  const r = CameraSettings.safeParse(read(KEY.settings));
  return r.success ? r.data : null;
}
export const saveSettings = (s: CameraSettingsT) => write(KEY.settings, s);

export function savedCalibration(w: number, h: number): CalibrationT | null {
  const r = Calibration.safeParse(read(KEY.calibration(w, h)));
  return r.success ? r.data : null;
}
export const saveCalibration = (c: CalibrationT) => write(KEY.calibration(c.width, c.height), c);

export function savedResolution(): { width: number; height: number } | null {
  const v = read(KEY.resolution) as { width?: unknown; height?: unknown } | null;
  return v && Number.isInteger(v.width) && Number.isInteger(v.height) ? { width: v.width as number, height: v.height as number } : null;
}
export const saveResolution = (r: { width: number; height: number } | null) => write(KEY.resolution, r);

// ---------------------------------------------------------------- IndexedDB: calibrations per device and resolution

const DB = 'roundel-camera',
  STORE = 'calibrations';

function openDb(): Promise<IDBDatabase> {
  return new Promise((resolve, reject) => {
    if (typeof indexedDB === 'undefined') return reject(new Error('no IndexedDB'));
    const req = indexedDB.open(DB, 1);
    req.onupgradeneeded = () => req.result.createObjectStore(STORE);
    req.onsuccess = () => resolve(req.result);
    req.onerror = () => reject(req.error);
  });
}

const calKey = (device: string, w: number, h: number) => `${device}/${w}x${h}`;

/** Stores a calibration under device id + resolution (and in localStorage, which startup reads synchronously). */
export async function storeCalibration(device: string, c: CalibrationT): Promise<void> {
  saveCalibration(c);
  const db = await openDb();
  await new Promise<void>((resolve, reject) => {
    const tx = db.transaction(STORE, 'readwrite');
    tx.objectStore(STORE).put(c, calKey(device, c.width, c.height));
    tx.oncomplete = () => resolve();
    tx.onerror = () => reject(tx.error);
  });
  db.close();
}

/** The calibration this device saved at this resolution, or null. */
export async function loadCalibration(device: string, w: number, h: number): Promise<CalibrationT | null> {
  try {
    const db = await openDb();
    const v = await new Promise<unknown>((resolve, reject) => {
      const req = db
        .transaction(STORE, 'readonly')
        .objectStore(STORE)
        .get(calKey(device, w, h));
      req.onsuccess = () => resolve(req.result);
      req.onerror = () => reject(req.error);
    });
    db.close();
    const r = Calibration.safeParse(v);
    return r.success ? r.data : null;
  } catch {
    return null;
  }
}
