// Records every published pose to CSV and to MCAP: the hub's live Foxglove topics (server/src/foxglove), JSON with JSON
// schemas for Foxglove and ros2msg/CDR PoseStamped for ROS 2 tools; camera states, scene and events when the hub gives them.
import { open, type FileHandle, mkdir, stat } from 'node:fs/promises';
import { join } from 'node:path';
import type { IWritable } from '@mcap/core';
import type { CameraInfo, HandoffEvent, Pose } from '@roundel/protocol';
import { McapFoxgloveChannels } from '../foxglove/mcap-channels.ts';
import { POSES_TOPIC, targetPoseTopic } from '../foxglove/channels.ts';
import { TimedMcapWriter } from './mcap-timed-writer.ts';

export interface RecorderOptions {
  /** Directory for the files (created if missing). */
  dir: string;
  /** File name without extension (default `roundel-<ISO time>`). */
  baseName?: string;
  /** Default both. */
  formats?: ('csv' | 'mcap')[];
  /** Hub clock, ms (default Date.now). */
  now?: () => number;
}

export interface RecordingSummary {
  csvPath: string | null;
  mcapPath: string | null;
  /** Pose rows written (one per target per publish). */
  poses: number;
  csvBytes: number;
  mcapBytes: number;
  startMs: number;
  endMs: number;
  durationMs: number;
}

/** An MCAP chunk is written once it spans this long (or was opened this long ago), ms: chunks span less than a
 * second, and a crash costs at most the last second of the MCAP file. */
export const MCAP_CHUNK_MS = 900;

export const CSV_HEADER = 'time_ms,target,x,y,z,vx,vy,vz,cov_xx,cov_xy,cov_xz,cov_yx,cov_yy,cov_yz,cov_zx,cov_zy,cov_zz,cameras,latency_ms';

/** Topic with every pose as published on the wire (roundel.Poses). */
export const MCAP_POSES_TOPIC = POSES_TOPIC;
/** Per-target topic with a foxglove.PoseInFrame, for Foxglove's 3D and plot panels. */
export const mcapTargetTopic = targetPoseTopic;

class FileWritable implements IWritable {
  private pos = 0n;
  constructor(private readonly fh: FileHandle) {}
  async write(buffer: Uint8Array): Promise<unknown> {
    await this.fh.write(buffer);
    this.pos += BigInt(buffer.byteLength);
    return undefined;
  }
  position(): bigint {
    return this.pos;
  }
}

const csvNum = (x: number) => (Number.isFinite(x) ? String(x) : '');

export function poseToCsvRow(p: Pose, timeMs: number): string {
  const c = p.covariance;
  return [
    csvNum(p.timeMs ?? timeMs),
    p.targetId,
    ...p.position.map(csvNum),
    ...p.velocity.map(csvNum),
    ...Array.from({ length: 9 }, (_, i) => csvNum(c[i] ?? NaN)),
    p.cameras.join(';'),
    csvNum(p.latencyMs),
  ].join(',');
}

export class Recorder {
  private readonly opts: RecorderOptions;
  private readonly now: () => number;
  private chain: Promise<unknown> = Promise.resolve();
  private failure: Error | undefined;
  private csv: FileHandle | undefined;
  private mcapFile: FileHandle | undefined;
  private mcap: TimedMcapWriter | undefined;
  /** Log time (ms) of the open MCAP chunk's first message, and the wall-clock time it was opened. */
  private chunkFirstMs = 0;
  private chunkOpenedMs = 0;
  private chunkTimer: NodeJS.Timeout | undefined;
  private mcapWritable: FileWritable | undefined;
  private channels: McapFoxgloveChannels | undefined;
  private count = 0;
  private startMs = 0;
  private csvPath: string | null = null;
  private mcapPath: string | null = null;
  private csvBytes = 0;

  constructor(opts: RecorderOptions) {
    if (!opts || typeof opts.dir !== 'string' || !opts.dir) throw new Error('Recorder: options.dir must be a directory path');
    const formats = opts.formats ?? ['csv', 'mcap'];
    if (!formats.length || formats.some((f) => f !== 'csv' && f !== 'mcap'))
      throw new Error(`Recorder: formats must be a non-empty subset of ['csv', 'mcap']`);
    this.opts = { ...opts, formats };
    this.now = opts.now ?? Date.now;
  }

  get active(): boolean {
    return this.csv !== undefined || this.mcap !== undefined;
  }

  async start(): Promise<{ csvPath: string | null; mcapPath: string | null }> {
    if (this.active) throw new Error('Recorder: already recording; stop() first');
    await mkdir(this.opts.dir, { recursive: true, mode: 0o700 });
    this.startMs = this.now();
    const base = this.opts.baseName ?? `roundel-${new Date(this.startMs).toISOString().replace(/[:.]/g, '-')}`;
    const formats = this.opts.formats!;
    this.count = 0;
    this.csvBytes = 0;
    this.failure = undefined;
    if (formats.includes('csv')) {
      this.csvPath = join(this.opts.dir, `${base}.csv`);
      this.csv = await open(this.csvPath, 'w', 0o600);
      const head = CSV_HEADER + '\n';
      await this.csv.write(head);
      this.csvBytes = head.length;
    } else this.csvPath = null;
    if (formats.includes('mcap')) {
      this.mcapPath = join(this.opts.dir, `${base}.mcap`);
      this.mcapFile = await open(this.mcapPath, 'w', 0o600);
      this.mcapWritable = new FileWritable(this.mcapFile);
      this.mcap = new TimedMcapWriter(this.mcapWritable);
      await this.mcap.start({ profile: '', library: 'roundel hub' });
      this.channels = new McapFoxgloveChannels(this.mcap);
      await this.channels.start();
      // A chunk is written once it spans MCAP_CHUNK_MS of log time, and at the latest that long after it was opened.
      this.chunkTimer = setInterval(() => {
        const mcap = this.mcap;
        if (mcap && mcap.pending > 0 && Date.now() - this.chunkOpenedMs >= MCAP_CHUNK_MS) this.enqueue(() => mcap.flushChunk());
      }, 100);
      this.chunkTimer.unref();
    } else this.mcapPath = null;
    return { csvPath: this.csvPath, mcapPath: this.mcapPath };
  }

  /** Queue one publish (all targets of a `poses` message); writes happen in order in the background. */
  record(timeMs: number, poses: readonly Pose[]): void {
    if (!this.active || poses.length === 0) return;
    this.count += poses.length;
    const rows = poses.map((p) => poseToCsvRow(p, timeMs)).join('\n') + '\n';
    this.csvBytes += Buffer.byteLength(rows);
    const snapshot = poses.map((p) => ({ ...p }));
    this.enqueue(async () => {
      if (this.csv) await this.csv.write(rows);
      if (this.mcap) {
        await this.chunkBefore(timeMs);
        await this.channels!.writePoses(timeMs, snapshot);
      }
    });
  }

  /** Queue the cameras (states, footprints, transforms) at one time; MCAP only. */
  recordState(timeMs: number, cameras: readonly CameraInfo[]): void {
    if (!this.mcap) return;
    const snapshot = cameras.map((c) => ({ ...c }));
    this.enqueue(async () => {
      if (!this.mcap) return;
      await this.chunkBefore(timeMs);
      await this.channels!.writeState(timeMs, snapshot);
    });
  }

  /** Queue one hand-off event; MCAP only. */
  recordEvent(e: HandoffEvent): void {
    if (!this.mcap) return;
    const copy = { ...e };
    this.enqueue(async () => {
      if (!this.mcap) return;
      await this.chunkBefore(this.now());
      await this.channels!.writeEvent(copy);
    });
  }

  /** MCAP messages written so far, by topic. */
  mcapCounts(): Map<string, number> {
    return new Map(this.channels?.counts ?? []);
  }

  /** Current size and duration (MCAP bytes are those written so far; chunks are flushed as they fill). */
  status(): { active: boolean; poses: number; csvBytes: number; mcapBytes: number; durationMs: number } {
    return {
      active: this.active,
      poses: this.count,
      csvBytes: this.csvBytes,
      mcapBytes: Number(this.mcapWritable?.position() ?? 0n),
      durationMs: this.active ? this.now() - this.startMs : 0,
    };
  }

  async stop(): Promise<RecordingSummary> {
    if (!this.active) throw new Error('Recorder: not recording');
    const endMs = this.now();
    if (this.chunkTimer) clearInterval(this.chunkTimer);
    this.chunkTimer = undefined;
    await this.chain;
    const csv = this.csv,
      mcap = this.mcap,
      mcapFile = this.mcapFile;
    this.csv = undefined;
    this.mcap = undefined;
    this.mcapFile = undefined;
    this.mcapWritable = undefined;
    if (mcap) await mcap.end();
    await csv?.close();
    await mcapFile?.close();
    if (this.failure) throw new Error(`Recorder: writing failed: ${this.failure.message}`);
    return {
      csvPath: this.csvPath,
      mcapPath: this.mcapPath,
      poses: this.count,
      csvBytes: this.csvPath ? (await stat(this.csvPath)).size : 0,
      mcapBytes: this.mcapPath ? (await stat(this.mcapPath)).size : 0,
      startMs: this.startMs,
      endMs,
      durationMs: endMs - this.startMs,
    };
  }

  private enqueue(fn: () => Promise<void>): void {
    this.chain = this.chain.then(fn).catch((e: Error) => {
      this.failure ??= e;
    });
  }

  /** Ends the open MCAP chunk when it spans MCAP_CHUNK_MS of log time, and notes when a new one opens. */
  private async chunkBefore(timeMs: number): Promise<void> {
    const mcap = this.mcap!;
    if (mcap.pending > 0 && timeMs - this.chunkFirstMs >= MCAP_CHUNK_MS) await mcap.flushChunk();
    if (mcap.pending === 0) {
      this.chunkFirstMs = timeMs;
      this.chunkOpenedMs = Date.now();
    }
  }
}
