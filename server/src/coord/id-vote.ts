// Per-track marker-ID vote: confidence-weighted reads that decay with time, a threshold to take an ID and a much
// larger margin to ever change it, so a momentary misread (or a few) never flips a published ID.

export interface IdVoteSettings {
  /** Votes halve after this long, ms: how far back "recent frames" reach. Default 2000. */
  idVoteHalfLifeMs: number;
  /** Confidence-weighted votes an ID needs before a track takes it (reads of confidence c count c). Default 1.5 (two good reads). */
  idConfirmVotes: number;
  /** A track takes (or changes to) an ID only when it has this many times the votes of every other ID. Default 2 to take, ×idSwitchRatio to change. */
  idLeadRatio: number;
  /** A track's ID changes only when another ID has this many times its votes (and at least idConfirmVotes): seconds of consistent contrary reads. Default 4. */
  idSwitchRatio: number;
}

export const DEFAULT_ID_VOTE_SETTINGS: Readonly<IdVoteSettings> = Object.freeze({
  idVoteHalfLifeMs: 2000,
  idConfirmVotes: 1.5,
  idLeadRatio: 2,
  idSwitchRatio: 4,
});

export class IdVote {
  private votes = new Map<number, number>();
  private timeMs = -Infinity;
  /** The ID this vote settled on (undefined until one is confirmed). */
  id: number | undefined;
  /** Reads added so far (any ID). */
  reads = 0;

  /** Adds one read of `id` with confidence 0..1 at hub time `timeMs` (older reads are decayed first). */
  add(id: number, confidence: number, timeMs: number, s: IdVoteSettings): void {
    this.decayTo(timeMs, s);
    const c = Number.isFinite(confidence) ? Math.min(1, Math.max(0, confidence)) : 0;
    if (c <= 0) return;
    this.votes.set(id, (this.votes.get(id) ?? 0) + c);
    this.reads++;
  }

  private decayTo(timeMs: number, s: IdVoteSettings): void {
    if (timeMs > this.timeMs) {
      if (Number.isFinite(this.timeMs)) {
        const k = Math.pow(0.5, (timeMs - this.timeMs) / s.idVoteHalfLifeMs);
        for (const [id, v] of this.votes) {
          if (v * k < 1e-6) this.votes.delete(id);
          else this.votes.set(id, v * k);
        }
      }
      this.timeMs = timeMs;
    }
  }

  /** Current (decayed at the last read) votes of an ID. */
  votesFor(id: number): number {
    return this.votes.get(id) ?? 0;
  }

  /** The ID with the most votes, its votes and the runner-up's. */
  leader(): { id: number; votes: number; runnerUp: number } | null {
    let best: number | undefined,
      bv = 0,
      second = 0;
    for (const [id, v] of this.votes) {
      if (v > bv) {
        second = bv;
        bv = v;
        best = id;
      } else if (v > second) second = v;
    }
    return best === undefined ? null : { id: best, votes: bv, runnerUp: second };
  }

  /**
   * The ID the vote supports now: the current one unless another has idSwitchRatio × its votes; a first ID once it
   * has idConfirmVotes and idLeadRatio × the runner-up. `taken(id)` says another live track holds that ID (then it is not taken here).
   */
  decide(s: IdVoteSettings, taken: (id: number) => boolean): number | undefined {
    const l = this.leader();
    if (!l || l.id === this.id) return this.id;
    if (l.votes < s.idConfirmVotes || l.votes < s.idLeadRatio * l.runnerUp) return this.id;
    if (this.id !== undefined && l.votes < s.idSwitchRatio * this.votesFor(this.id)) return this.id;
    if (taken(l.id)) return this.id;
    return l.id;
  }

  /** Share of all current votes that agree with `id`, 0..1. */
  share(id: number): number {
    let sum = 0;
    for (const v of this.votes.values()) sum += v;
    return sum > 0 ? (this.votes.get(id) ?? 0) / sum : 0;
  }
}
