// An MCAP writer whose caller decides when a chunk ends (`flushChunk`), so a recording never holds more than a
// chunk's worth of messages in memory: the Recorder ends one at least every second, and a crash loses at most that.
// Built from @mcap/core's record and chunk builders; the file is read by @mcap/core's indexed and stream readers.
import { McapChunkBuilder, McapRecordBuilder, Opcode, type IWritable, type McapTypes } from '@mcap/core';

type Schema = McapTypes.Schema;
type Channel = McapTypes.Channel;
type Message = McapTypes.Message;

export class TimedMcapWriter {
  private readonly records = new McapRecordBuilder();
  private readonly chunk = new McapChunkBuilder({ useMessageIndex: true });
  private readonly schemas = new Map<number, Schema>();
  private readonly channels = new Map<number, Channel>();
  private readonly inFile = { schemas: new Set<number>(), channels: new Set<number>() };
  private readonly chunkIndexes: McapTypes.ChunkIndex[] = [];
  private readonly stats: McapTypes.Statistics = {
    messageCount: 0n,
    schemaCount: 0,
    channelCount: 0,
    attachmentCount: 0,
    metadataCount: 0,
    chunkCount: 0,
    messageStartTime: 0n,
    messageEndTime: 0n,
    channelMessageCounts: new Map(),
  };

  constructor(private readonly out: IWritable) {}

  /** Messages waiting in the open chunk. */
  get pending(): number {
    return this.chunk.numMessages;
  }

  async start(header: McapTypes.Header): Promise<void> {
    this.records.writeMagic();
    this.records.writeHeader(header);
    await this.write();
  }

  registerSchema(info: Omit<Schema, 'id'>): number {
    const id = this.schemas.size + 1;
    this.schemas.set(id, { ...info, id });
    this.stats.schemaCount++;
    return id;
  }

  registerChannel(info: Omit<Channel, 'id'>): number {
    const id = this.channels.size;
    this.channels.set(id, { ...info, id });
    this.stats.channelCount++;
    return id;
  }

  /** Adds a message to the open chunk (nothing is written until flushChunk). */
  addMessage(m: Message): void {
    const channel = this.channels.get(m.channelId);
    if (!channel) throw new Error(`TimedMcapWriter: no channel ${m.channelId}`);
    if (!this.inFile.channels.has(channel.id)) {
      if (channel.schemaId !== 0 && !this.inFile.schemas.has(channel.schemaId)) {
        this.chunk.addSchema(this.schemas.get(channel.schemaId) as Schema);
        this.inFile.schemas.add(channel.schemaId);
      }
      this.chunk.addChannel(channel);
      this.inFile.channels.add(channel.id);
    }
    this.chunk.addMessage(m);
    const s = this.stats;
    if (s.messageCount === 0n || m.logTime < s.messageStartTime) s.messageStartTime = m.logTime;
    if (s.messageCount === 0n || m.logTime > s.messageEndTime) s.messageEndTime = m.logTime;
    s.messageCount++;
    s.channelMessageCounts.set(m.channelId, (s.channelMessageCounts.get(m.channelId) ?? 0n) + 1n);
  }

  /** Writes the open chunk (if it holds messages) with its message indexes. */
  async flushChunk(): Promise<void> {
    if (this.chunk.numMessages === 0) return;
    const data = this.chunk.buffer.slice();
    const chunkStartOffset = this.out.position();
    const chunkLength = this.records.writeChunk({
      messageStartTime: this.chunk.messageStartTime,
      messageEndTime: this.chunk.messageEndTime,
      uncompressedSize: BigInt(data.byteLength),
      uncompressedCrc: 0,
      compression: '',
      records: data,
    });
    const indexStart = chunkStartOffset + chunkLength;
    let messageIndexLength = 0n;
    const messageIndexOffsets = new Map<number, bigint>();
    for (const index of this.chunk.indices) {
      messageIndexOffsets.set(index.channelId, indexStart + messageIndexLength);
      messageIndexLength += this.records.writeMessageIndex(index);
    }
    this.chunkIndexes.push({
      messageStartTime: this.chunk.messageStartTime,
      messageEndTime: this.chunk.messageEndTime,
      chunkStartOffset,
      chunkLength,
      messageIndexOffsets,
      messageIndexLength,
      compression: '',
      compressedSize: BigInt(data.byteLength),
      uncompressedSize: BigInt(data.byteLength),
    });
    this.stats.chunkCount++;
    this.chunk.reset();
    await this.write();
  }

  /** Last chunk, data end, summary (schemas, channels, statistics, chunk indexes), summary offsets, footer. */
  async end(): Promise<void> {
    await this.flushChunk();
    this.records.writeDataEnd({ dataSectionCrc: 0 });
    await this.write();
    const summaryStart = this.out.position();
    const offsets: McapTypes.SummaryOffset[] = [];
    const group = (opcode: Opcode, writeAll: () => bigint) => {
      const groupStart = summaryStart + BigInt(this.records.length);
      const groupLength = writeAll();
      if (groupLength > 0n) offsets.push({ groupOpcode: opcode, groupStart, groupLength });
    };
    group(Opcode.SCHEMA, () => [...this.schemas.values()].reduce((n, s) => n + this.records.writeSchema(s), 0n));
    group(Opcode.CHANNEL, () => [...this.channels.values()].reduce((n, c) => n + this.records.writeChannel(c), 0n));
    group(Opcode.STATISTICS, () => this.records.writeStatistics(this.stats));
    group(Opcode.CHUNK_INDEX, () => this.chunkIndexes.reduce((n, c) => n + this.records.writeChunkIndex(c), 0n));
    const summaryOffsetStart = summaryStart + BigInt(this.records.length);
    for (const o of offsets) this.records.writeSummaryOffset(o);
    this.records.writeFooter({ summaryStart, summaryOffsetStart, summaryCrc: 0 });
    this.records.writeMagic();
    await this.write();
  }

  private async write(): Promise<void> {
    const buf = this.records.buffer.slice();
    this.records.reset();
    await this.out.write(buf);
  }
}
