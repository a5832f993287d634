//! [`Replay`]: uniform and proportional experience replay (II-C).
//!
//! A transition is stored compactly: the two views (`s` and `s'`) as `u8` codes
//! ([`ObsCodec`]: an index into a table of the distinct f32 values observed, 49
//! bytes each instead of 196), the two action histories and the reward as `f32`,
//! and one byte for the action and the `terminated` / `truncated` flags, kept
//! apart so that the truncation policy is applied when targets are computed,
//! in one record of whole 64-byte cache lines. For `best` that is 98 + 132 + 1
//! = 231 bytes a transition, 4 lines (256 bytes), 26 MB for 100 000 (f32
//! views: 525 bytes, 53 MB). A seen map ([`crate::Config::seen_map`]) is
//! stored as codes of the same table after each view, one byte a cell (its
//! seen and visit channels, 0 or 1, are codes 0 and 2): for `seen-map` (15 x 15,
//! three channels) 2 x (49 + 675) + 132 + 1 = 1581 bytes a transition, 25
//! lines (1600 bytes), 160 MB for 100 000 (f32: 5921 bytes, 592 MB).

use crate::config::{ReplayConfig, ReplayKind, Truncation};
use crate::kernels::Simd;
use crate::Error;
use rand::Rng;

/// The table of observation values behind the replay's `u8` view codes: code
/// `k` stands for the `k`-th distinct f32 value (by bit pattern) met, after the
/// three it starts with, 0, 0.5 and 1 (so the task's default scale, 0, 0.5, 1,
/// is coded 0, 1, 2, as intensity times 2 was before). Decoding is a table
/// look-up, so every value comes back bit for bit, whatever the observation
/// scale ([`worldgen::task::ObservationScale`]: the code's `image-max` adds
/// 150/255 on Fig. 1, other worlds their own levels); at most 256 distinct values
/// per replay. Codes only ever get added, so stored views never change meaning.
#[derive(Clone, Debug)]
pub struct ObsCodec {
    values: [f32; 256],
    len: usize,
}

impl Default for ObsCodec {
    fn default() -> Self {
        let mut values = [0.0f32; 256];
        values[..3].copy_from_slice(&[0.0, 0.5, 1.0]);
        ObsCodec { values, len: 3 }
    }
}

impl ObsCodec {
    /// Codes `obs` into `out` (same length), adding values not met before.
    /// [`Error::ObservationValue`] for a NaN, or for a 257th distinct value.
    pub fn encode(&mut self, obs: &[f32], out: &mut [u8]) -> Result<(), Error> {
        assert_eq!(obs.len(), out.len());
        for (o, &v) in out.iter_mut().zip(obs) {
            let bits = v.to_bits();
            let k = match self.values[..self.len]
                .iter()
                .position(|x| x.to_bits() == bits)
            {
                Some(k) => k,
                None if v.is_nan() || self.len == 256 => return Err(Error::ObservationValue(v)),
                None => {
                    self.values[self.len] = v;
                    self.len += 1;
                    self.len - 1
                }
            };
            *o = k as u8;
        }
        Ok(())
    }

    /// The value of every code (codes not yet given are 0).
    pub fn table(&self) -> &[f32; 256] {
        &self.values
    }

    /// The values met so far, in code order.
    pub fn values(&self) -> &[f32] {
        &self.values[..self.len]
    }
}

const TERMINATED: u8 = 1 << 2;
const TRUNCATED: u8 = 1 << 3;

/// One transition as given to [`Replay::push`].
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    /// The view of `s` as codes of the replay's [`ObsCodec`] ([`Replay::encode`]),
    /// followed by its seen map's codes when the replay has one
    /// ([`Replay::with_seen_map`]).
    pub obs: &'a [u8],
    /// The action history of `s`.
    pub hist: &'a [f32],
    /// Index of the action taken (0..4).
    pub action: u8,
    /// Reward of the step.
    pub reward: f32,
    /// The view of `s'` as codes (then its seen map's, as `obs`).
    pub next_obs: &'a [u8],
    /// The action history of `s'`.
    pub next_hist: &'a [f32],
    /// `s'` is terminal (target or off the map).
    pub terminated: bool,
    /// The episode was cut by the step limit at `s'`.
    pub truncated: bool,
}

/// One cache line of a [`Store`]; every record starts on one.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Line([u8; LINE]);

/// Bytes per cache line.
const LINE: usize = 64;

/// Transitions as records of whole cache lines, one record per transition:
/// the histories and the reward (`f32`, native byte order), the byte of action
/// and flags, then the view (and seen-map) codes of `s` and `s'`. Records on
/// line boundaries, in one array, so that a minibatch row is as few cache lines
/// as its bytes need (`best`: 231 bytes, 4 lines; as three arrays, views,
/// floats and flags, it was 6 or 7, each row's lines a cache miss of the
/// learning step on a replay of tens of megabytes).
#[derive(Clone, Debug)]
struct Store {
    /// View codes per state.
    obs_len: usize,
    /// History (and visit trace) floats per state.
    hist_len: usize,
    /// Seen-map codes per state, after the view's.
    map_len: usize,
    /// Lines per record.
    lines_per: usize,
    lines: Vec<Line>,
}

impl Store {
    fn new(obs_len: usize, hist_len: usize, map_len: usize) -> Store {
        let bytes = 4 * (2 * hist_len + 1) + 1 + 2 * (obs_len + map_len);
        Store {
            obs_len,
            hist_len,
            map_len,
            lines_per: bytes.div_ceil(LINE),
            lines: Vec::new(),
        }
    }

    fn len(&self) -> usize {
        self.lines.len() / self.lines_per
    }

    fn clear(&mut self) {
        self.lines.clear();
    }

    /// Where the flags byte and the codes start in a record.
    fn meta_at(&self) -> usize {
        4 * (2 * self.hist_len + 1)
    }

    /// Record `i` as bytes.
    fn record(&self, i: usize) -> &[u8] {
        let l = &self.lines[i * self.lines_per..(i + 1) * self.lines_per];
        // SAFETY: `Line` is `repr(C)` around `[u8; LINE]`, so its size is
        // `LINE` with no padding and every byte is an initialised `u8`; the
        // borrow of `l` covers exactly these bytes
        unsafe { std::slice::from_raw_parts(l.as_ptr().cast::<u8>(), l.len() * LINE) }
    }

    fn record_mut(&mut self, i: usize) -> &mut [u8] {
        let l = &mut self.lines[i * self.lines_per..(i + 1) * self.lines_per];
        // SAFETY: as for `record`; any byte values are valid for `Line`
        unsafe { std::slice::from_raw_parts_mut(l.as_mut_ptr().cast::<u8>(), l.len() * LINE) }
    }

    /// The action and flags of record `i`.
    fn meta(&self, i: usize) -> u8 {
        self.record(i)[self.meta_at()]
    }

    fn push(&mut self, t: &Transition) {
        assert_eq!(t.obs.len(), self.obs_len + self.map_len);
        assert_eq!(t.hist.len(), self.hist_len);
        let n = self.len();
        self.lines.resize((n + 1) * self.lines_per, Line([0; LINE]));
        self.write(n, t);
    }

    /// Overwrites record `i` with `t`.
    fn write(&mut self, i: usize, t: &Transition) {
        let (ol, hl, m) = (self.obs_len + self.map_len, self.hist_len, self.meta_at());
        let r = self.record_mut(i);
        put_floats(&mut r[..4 * hl], t.hist);
        put_floats(&mut r[4 * hl..8 * hl], t.next_hist);
        r[8 * hl..8 * hl + 4].copy_from_slice(&t.reward.to_ne_bytes());
        r[m] = Self::meta_of(t);
        r[m + 1..m + 1 + ol].copy_from_slice(t.obs);
        r[m + 1 + ol..m + 1 + 2 * ol].copy_from_slice(t.next_obs);
    }

    fn meta_of(t: &Transition) -> u8 {
        t.action
            | if t.terminated { TERMINATED } else { 0 }
            | if t.truncated { TRUNCATED } else { 0 }
    }

    /// Overwrites the first `k` history values of record `j`'s `s` (and, unless
    /// it is terminal, of its `s'`) with `history`.
    fn set_history(&mut self, j: usize, history: &[f32]) {
        let (hl, k) = (self.hist_len, history.len());
        let terminal = self.meta(j) & TERMINATED != 0;
        let r = self.record_mut(j);
        put_floats(&mut r[..4 * k], history);
        if !terminal {
            put_floats(&mut r[4 * hl..4 * (hl + k)], history);
        }
    }

    /// Overwrites record `i` with record `j` of `src` (same shape).
    fn set_from(&mut self, i: usize, src: &Store, j: usize) {
        let lp = self.lines_per;
        self.lines[i * lp..(i + 1) * lp].copy_from_slice(&src.lines[j * lp..(j + 1) * lp]);
    }

    fn push_from(&mut self, src: &Store, j: usize) {
        let lp = self.lines_per;
        self.lines
            .extend_from_slice(&src.lines[j * lp..(j + 1) * lp]);
    }

    /// Starts loading record `i` into the cache ([`crate::kernels::prefetch`]).
    fn prefetch(&self, i: usize) {
        crate::kernels::prefetch(&self.lines[i * self.lines_per..(i + 1) * self.lines_per]);
    }

    /// Writes record `i` into row `row` of the batch, views through `table`
    /// (`small`: every code is below 16).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn decode<S: Simd>(
        &self,
        s: S,
        i: usize,
        row: usize,
        out: &mut Batch,
        truncation: Truncation,
        table: &[f32; 256],
        small: bool,
    ) {
        let (ol, hl, ml) = (self.obs_len, self.hist_len, self.map_len);
        let n = ol + hl + ml;
        let bs = ol + ml;
        let at = self.meta_at();
        let r = self.record(i);
        let codes = &r[at + 1..at + 1 + 2 * bs];
        // input: view, history (and trace), seen map
        for (x, b, f) in [
            (
                &mut out.x[row * n..(row + 1) * n],
                &codes[..bs],
                &r[..4 * hl],
            ),
            (
                &mut out.x_next[row * n..(row + 1) * n],
                &codes[bs..],
                &r[4 * hl..8 * hl],
            ),
        ] {
            s.lookup(table, small, &b[..ol], &mut x[..ol]);
            get_floats(&mut x[ol..ol + hl], f);
            s.lookup(table, small, &b[ol..], &mut x[ol + hl..]);
        }
        let m = r[at];
        out.actions[row] = (m & 3) as usize;
        out.rewards[row] = f32::from_ne_bytes(r[8 * hl..8 * hl + 4].try_into().expect("4 bytes"));
        out.bootstrap[row] =
            m & TERMINATED == 0 && (m & TRUNCATED == 0 || truncation == Truncation::Bootstrap);
    }
}

/// `dst` (4 bytes a value) = `src` in native byte order.
#[inline]
fn put_floats(dst: &mut [u8], src: &[f32]) {
    assert_eq!(dst.len(), 4 * src.len());
    for (d, &v) in dst.chunks_exact_mut(4).zip(src) {
        d.copy_from_slice(&v.to_ne_bytes());
    }
}

/// `dst` = the values of `src` (4 bytes each, native byte order), bit for bit;
/// fixed-size moves (a `copy_from_slice` of the 16 values of a history was a
/// call to `memcpy`, measured as 6% of a learning step).
#[inline]
fn get_floats(dst: &mut [f32], src: &[u8]) {
    assert_eq!(4 * dst.len(), src.len());
    for (d, s) in dst.iter_mut().zip(src.chunks_exact(4)) {
        *d = f32::from_ne_bytes(s.try_into().expect("4 bytes"));
    }
}

/// Records a [`Ring`] reserves room for when it is made (at 4 lines a record,
/// 256 MiB of address space).
const RESERVE_MAX: usize = 1 << 20;

/// A ring of at most `cap` transitions overwriting its oldest.
#[derive(Clone, Debug)]
struct Ring {
    store: Store,
    cap: usize,
    next: usize,
}

impl Ring {
    fn new(cap: usize, mut store: Store) -> Ring {
        // Room for the whole ring at once, so that it never grows by copying
        // (growing by doubling moved about twice its final size, and touched
        // pages twice, in every run). Only address space is taken: the pages
        // are mapped as records are written. Up to `RESERVE_MAX` records; a
        // failed reservation only leaves growth to `push`.
        let lines = cap.min(RESERVE_MAX) * store.lines_per;
        let _ = store.lines.try_reserve_exact(lines);
        Ring {
            store,
            cap,
            next: 0,
        }
    }

    fn len(&self) -> usize {
        self.store.len()
    }

    fn push(&mut self, t: &Transition) {
        if self.store.len() < self.cap {
            self.store.push(t);
        } else {
            self.store.write(self.next, t);
        }
        self.next = (self.next + 1) % self.cap;
    }

    fn push_from(&mut self, src: &Store, j: usize) {
        if self.store.len() < self.cap {
            self.store.push_from(src, j);
        } else {
            self.store.set_from(self.next, src, j);
        }
        self.next = (self.next + 1) % self.cap;
    }
}

/// A minibatch, decoded for the network: inputs of `s` and `s'` (row-major,
/// `batch x (view + history + seen map)`), actions, rewards, and whether each target
/// bootstraps from `s'`.
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Inputs of `s`.
    pub x: crate::kernels::Floats,
    /// Inputs of `s'`.
    pub x_next: crate::kernels::Floats,
    /// Action indices.
    pub actions: Vec<usize>,
    /// Rewards.
    pub rewards: Vec<f32>,
    /// True where the target is `r + gamma * V(s')`, false where it is `r`.
    pub bootstrap: Vec<bool>,
    /// The record drawn for each row, in row order (scratch of [`Replay::sample`]).
    picks: Vec<usize>,
}

impl Batch {
    fn fit(&mut self, batch: usize, input_len: usize) {
        self.x.resize(batch * input_len, 0.0);
        self.x_next.resize(batch * input_len, 0.0);
        self.actions.resize(batch, 0);
        self.rewards.resize(batch, 0.0);
        self.bootstrap.resize(batch, false);
    }
}

/// Experience replay, uniform or proportional (see [`ReplayConfig`]).
#[derive(Clone, Debug)]
pub struct Replay {
    kind: ReplayKind,
    portion: f32,
    /// The uniform ring, or the proportional "other" (non-rewarding) section.
    other: Ring,
    /// The proportional rewarding section (unused for uniform).
    rewarding: Ring,
    /// The current episode's transitions (proportional only).
    pending: Store,
    /// [`ReplayConfig::shrink_batches`].
    shrink: bool,
    /// The values behind the view codes.
    codec: ObsCodec,
}

impl Replay {
    /// An empty replay for views of `obs_len` pixels and `hist_len` history features.
    pub fn new(config: &ReplayConfig, obs_len: usize, hist_len: usize) -> Replay {
        Replay::with_seen_map(config, obs_len, hist_len, 0)
    }

    /// An empty replay for views of `obs_len` pixels, `hist_len` history
    /// features and a seen map of `map_len` cells
    /// ([`crate::Config::seen_map_len`]), stored as codes after the view's
    /// (a [`Transition`]'s `obs` holds `obs_len + map_len` codes) and decoded
    /// after the history in the batch's inputs.
    pub fn with_seen_map(
        config: &ReplayConfig,
        obs_len: usize,
        hist_len: usize,
        map_len: usize,
    ) -> Replay {
        let (other_cap, rew_cap) = match config.kind {
            ReplayKind::Uniform => (config.capacity, 1),
            ReplayKind::Proportional => (config.capacity / 2, config.capacity / 2),
        };
        let store = || Store::new(obs_len, hist_len, map_len);
        Replay {
            kind: config.kind,
            portion: config.portion,
            other: Ring::new(other_cap.max(1), store()),
            rewarding: Ring::new(rew_cap.max(1), store()),
            pending: store(),
            shrink: config.shrink_batches,
            codec: ObsCodec::default(),
        }
    }

    /// Codes a view for [`Transition::obs`] / [`Transition::next_obs`] with this
    /// replay's [`ObsCodec`] (see there; `obs` and `out` of the same length).
    pub fn encode(&mut self, obs: &[f32], out: &mut [u8]) -> Result<(), Error> {
        self.codec.encode(obs, out)
    }

    /// The table behind the view codes.
    pub fn codec(&self) -> &ObsCodec {
        &self.codec
    }

    pub(crate) fn codec_mut(&mut self) -> &mut ObsCodec {
        &mut self.codec
    }

    /// Overwrites the first `history.len()` memory values of every transition of
    /// the current, not yet filed episode (proportional only) with `history`, for
    /// `s` and, unless the transition is terminal, for `s'` (a terminal `s'`
    /// keeps what it was stored with): [`crate::HistoryStorage::Code`] with an
    /// in-place history, where the code's transitions all point at the one
    /// history array until their episode is filed.
    pub fn set_pending_history(&mut self, history: &[f32]) {
        let p = &mut self.pending;
        assert!(history.len() <= p.hist_len);
        for j in 0..p.len() {
            p.set_history(j, history);
        }
    }

    /// Stores a transition: straight into the ring for uniform replay, aside until
    /// [`Replay::end_episode`] for proportional replay.
    pub fn push(&mut self, t: &Transition) {
        match self.kind {
            ReplayKind::Uniform => self.other.push(t),
            ReplayKind::Proportional => self.pending.push(t),
        }
    }

    /// Ends the current episode: for proportional replay its transitions go to the
    /// rewarding section if `rewarding` (the episode reached the target), else to
    /// the other one.
    pub fn end_episode(&mut self, rewarding: bool) {
        if self.kind == ReplayKind::Proportional {
            let ring = if rewarding {
                &mut self.rewarding
            } else {
                &mut self.other
            };
            for j in 0..self.pending.len() {
                ring.push_from(&self.pending, j);
            }
            self.pending.clear();
        }
    }

    /// Transitions that can be sampled: `(rewarding, other)`; for uniform replay
    /// everything counts as `other`.
    pub fn lens(&self) -> (usize, usize) {
        match self.kind {
            ReplayKind::Uniform => (0, self.other.len()),
            ReplayKind::Proportional => (self.rewarding.len(), self.other.len()),
        }
    }

    /// Transitions that can be sampled.
    pub fn len(&self) -> usize {
        let (a, b) = self.lens();
        a + b
    }

    /// Bytes the stored transitions take (views and seen maps as codes,
    /// histories and rewards as f32, a byte of action and flags each, every
    /// record padded to whole 64-byte cache lines), in both sections and the
    /// current episode's, without the vectors' spare capacity.
    pub fn stored_bytes(&self) -> usize {
        [&self.other.store, &self.rewarding.store, &self.pending]
            .iter()
            .map(|s| s.lines.len() * LINE)
            .sum()
    }

    /// True when nothing can be sampled yet.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Draws up to `batch` transitions with replacement into `out` and returns
    /// how many (0, and `out` untouched, when the replay is empty).
    /// Proportional: the first `round(portion * batch)` rows come from the
    /// rewarding section, the rest from the other; all `batch` from one section
    /// while the other is empty. With [`ReplayConfig::shrink_batches`] each
    /// section gives at most its length of its share and an empty one gives
    /// none, so fewer than `batch` rows can come back (0 when the only
    /// non-empty section's share is 0). Uniform: always `batch`.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        batch: usize,
        rng: &mut R,
        out: &mut Batch,
        truncation: Truncation,
    ) -> usize {
        let (nr, no) = self.lens();
        if nr + no == 0 {
            return 0;
        }
        let share = ((self.portion * batch as f32).round() as usize).min(batch);
        let (from_rewarding, rows) = if self.shrink && self.kind == ReplayKind::Proportional {
            let r = share.min(nr);
            (r, r + (batch - share).min(no))
        } else if nr == 0 {
            (0, batch)
        } else if no == 0 {
            (batch, batch)
        } else {
            (share, batch)
        };
        if rows == 0 {
            // shrink_batches with a share of 0 from the only non-empty section
            return 0;
        }
        let st = &self.other.store;
        let input_len = st.obs_len + st.hist_len + st.map_len;
        out.fit(rows, input_len);
        let table = self.codec.table();
        let ring = |row: usize| {
            if row < from_rewarding {
                &self.rewarding
            } else {
                &self.other
            }
        };
        // all rows drawn first (the same draws in the same order), each
        // record's cache lines requested as it is drawn, so that the misses
        // overlap instead of coming one row after another
        let mut picks = std::mem::take(&mut out.picks);
        picks.clear();
        for row in 0..rows {
            let ring = ring(row);
            let i = rng.random_range(0..ring.len());
            ring.store.prefetch(i);
            picks.push(i);
        }
        let small = self.codec.values().len() <= 16;
        crate::kernels::with_simd!(|simd| {
            for (row, &i) in picks.iter().enumerate() {
                ring(row)
                    .store
                    .decode(simd, i, row, out, truncation, table, small);
            }
        });
        out.picks = picks;
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn push_episode(r: &mut Replay, n: usize, tag: f32, rewarding: bool) {
        for k in 0..n {
            let obs = [k as u8 % 3; 2];
            r.push(&Transition {
                obs: &obs,
                hist: &[tag],
                action: (k % 4) as u8,
                reward: tag,
                next_obs: &obs,
                next_hist: &[tag],
                terminated: k + 1 == n,
                truncated: false,
            });
        }
        r.end_episode(rewarding);
    }

    fn config(kind: ReplayKind, capacity: usize, portion: f32) -> ReplayConfig {
        ReplayConfig {
            kind,
            capacity,
            portion,
            shrink_batches: false,
        }
    }

    #[test]
    fn proportional_batches_take_the_portion_from_the_rewarding_section() {
        for portion in [0.25f32, 0.5, 0.75] {
            let mut r = Replay::new(&config(ReplayKind::Proportional, 1000, portion), 2, 1);
            push_episode(&mut r, 30, 1.0, true);
            push_episode(&mut r, 400, 0.0, false);
            assert_eq!(r.lens(), (30, 400));
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let mut b = Batch::default();
            let (mut rewarding, mut total) = (0usize, 0usize);
            let mut seen = std::collections::BTreeSet::new();
            for _ in 0..2000 {
                assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 32);
                rewarding += b.rewards.iter().filter(|&&v| v == 1.0).count();
                total += 32;
                for row in 0..32 {
                    // the history column tags the section too
                    assert_eq!(b.x[row * 3 + 2], b.rewards[row]);
                    let level = (b.x[row * 3] * 2.0) as u32;
                    seen.insert((level, b.actions[row], b.rewards[row] as u32));
                }
            }
            let share = rewarding as f64 / total as f64;
            let want = (portion as f64 * 32.0).round() / 32.0;
            assert!((share - want).abs() < 1e-9, "portion {portion}: {share}");
            // within a section, draws are uniform: every (level, action) pair appears
            assert_eq!(seen.len(), 2 * 12);
        }
    }

    #[test]
    fn uniform_draws_are_uniform_over_the_ring() {
        let mut r = Replay::new(&config(ReplayKind::Uniform, 1000, 0.5), 2, 1);
        push_episode(&mut r, 100, 1.0, true);
        push_episode(&mut r, 300, 0.0, false);
        assert_eq!(r.lens(), (0, 400));
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut b = Batch::default();
        let mut ones = 0usize;
        let n = 4000 * 32;
        for _ in 0..4000 {
            r.sample(32, &mut rng, &mut b, Truncation::Terminal);
            ones += b.rewards.iter().filter(|&&v| v == 1.0).count();
        }
        // expected share 0.25, standard error about 0.0012
        let share = ones as f64 / n as f64;
        assert!((share - 0.25).abs() < 0.006, "{share}");
    }

    #[test]
    fn an_empty_section_falls_back_to_the_other() {
        let mut r = Replay::new(&config(ReplayKind::Proportional, 100, 0.5), 2, 1);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut b = Batch::default();
        assert_eq!(r.sample(4, &mut rng, &mut b, Truncation::Terminal), 0);
        push_episode(&mut r, 5, 0.0, false);
        assert_eq!(r.sample(8, &mut rng, &mut b, Truncation::Terminal), 8);
        assert!(b.rewards.iter().all(|&v| v == 0.0));
        let mut r = Replay::new(&config(ReplayKind::Proportional, 100, 0.5), 2, 1);
        push_episode(&mut r, 5, 1.0, true);
        assert_eq!(r.sample(8, &mut rng, &mut b, Truncation::Terminal), 8);
        assert!(b.rewards.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn proportional_holds_the_episode_until_it_ends_and_rings_overwrite_independently() {
        let mut r = Replay::new(&config(ReplayKind::Proportional, 20, 0.5), 2, 1);
        let obs = [0u8; 2];
        let t = Transition {
            obs: &obs,
            hist: &[2.0],
            action: 1,
            reward: 2.0,
            next_obs: &obs,
            next_hist: &[2.0],
            terminated: false,
            truncated: false,
        };
        r.push(&t);
        assert!(r.is_empty());
        r.end_episode(true);
        assert_eq!(r.lens(), (1, 0));
        push_episode(&mut r, 25, 0.0, false);
        assert_eq!(r.lens(), (1, 10));
        push_episode(&mut r, 3, 1.0, true);
        assert_eq!(r.lens(), (4, 10));
        // the newest ten of the 25 are kept: levels of k = 15..25
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut b = Batch::default();
        let mut actions = std::collections::BTreeSet::new();
        for _ in 0..200 {
            r.sample(2, &mut rng, &mut b, Truncation::Terminal);
            actions.insert((b.actions[1], b.bootstrap[1]));
        }
        // k = 15..24: actions k % 4 all appear; only k = 24 is terminal
        assert_eq!(
            actions.into_iter().collect::<Vec<_>>(),
            vec![(0, false), (0, true), (1, true), (2, true), (3, true)]
        );
    }

    #[test]
    fn truncation_policy_decides_bootstrapping() {
        let obs = [1u8, 2];
        for (term, trunc, policy, want) in [
            (false, false, Truncation::Terminal, true),
            (true, false, Truncation::Terminal, false),
            (false, true, Truncation::Terminal, false),
            (false, true, Truncation::Bootstrap, true),
            (true, false, Truncation::Bootstrap, false),
        ] {
            let mut r = Replay::new(&config(ReplayKind::Uniform, 4, 0.5), 2, 0);
            r.push(&Transition {
                obs: &obs,
                hist: &[],
                action: 3,
                reward: 0.5,
                next_obs: &obs,
                next_hist: &[],
                terminated: term,
                truncated: trunc,
            });
            let mut b = Batch::default();
            r.sample(1, &mut ChaCha8Rng::seed_from_u64(0), &mut b, policy);
            assert_eq!(b.bootstrap[0], want, "{term} {trunc} {policy:?}");
            assert_eq!(&b.x[..], [0.5, 1.0]);
            assert_eq!((b.actions[0], b.rewards[0]), (3, 0.5));
        }
    }

    #[test]
    fn shrunk_batches_take_what_each_section_has() {
        let mut c = config(ReplayKind::Proportional, 10_000, 0.5);
        c.shrink_batches = true;
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut b = Batch::default();
        // rewarding transitions: 3, 16 and 40, beside 1000 others
        for (rewarding, want) in [(3usize, 3 + 16), (16, 32), (40, 32)] {
            let mut r = Replay::new(&c, 2, 1);
            push_episode(&mut r, 1000, 0.0, false);
            push_episode(&mut r, rewarding, 1.0, true);
            for _ in 0..50 {
                let rows = r.sample(32, &mut rng, &mut b, Truncation::Terminal);
                assert_eq!(rows, want, "{rewarding} rewarding");
                assert_eq!(b.rewards.len(), rows);
                assert_eq!(b.x.len(), rows * 3);
                // the rewarding rows first, min(len, 16) of them
                let ones = b.rewards.iter().filter(|&&v| v == 1.0).count();
                assert_eq!(ones, rewarding.min(16));
                assert!(b.rewards[..ones].iter().all(|&v| v == 1.0));
            }
            // without shrink_batches: always 32, 16 of them rewarding
            let mut full = r.clone();
            full.shrink = false;
            assert_eq!(full.sample(32, &mut rng, &mut b, Truncation::Terminal), 32);
            assert_eq!(b.rewards.iter().filter(|&&v| v == 1.0).count(), 16);
        }
        // an empty section gives nothing and is not made up by the other (the
        // code's draw_batch: the other half's indices only)
        let mut r = Replay::new(&c, 2, 1);
        push_episode(&mut r, 1000, 0.0, false);
        assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 16);
        assert!(b.rewards.iter().all(|&v| v == 0.0));
        let mut r = Replay::new(&c, 2, 1);
        push_episode(&mut r, 5, 1.0, true);
        assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 5);
        // a short other section: 16 + 7
        push_episode(&mut r, 7, 0.0, false);
        assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 5 + 7);
        // uniform replay is unaffected
        let mut u = config(ReplayKind::Uniform, 100, 0.5);
        u.shrink_batches = true;
        let mut r = Replay::new(&u, 2, 1);
        push_episode(&mut r, 3, 1.0, true);
        assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 32);
    }

    #[test]
    fn records_are_whole_cache_lines_and_every_field_round_trips() {
        // 49 view codes and 3 history values a state: 4 * 7 + 1 + 98 = 127
        // bytes, 2 lines
        let mut r = Replay::new(&config(ReplayKind::Uniform, 100, 0.5), 49, 3);
        let odd = [-0.0f32, f32::from_bits(0x7fc0_1234), 1.0e-30];
        let n = 5;
        for k in 0..n {
            let obs: Vec<u8> = (0..49).map(|c| ((c + k) % 3) as u8).collect();
            let next: Vec<u8> = (0..49).map(|c| ((2 * c + k) % 3) as u8).collect();
            let hist = [odd[k % 3], k as f32, -(k as f32)];
            let next_hist = [k as f32 + 0.5, odd[(k + 1) % 3], 7.0];
            r.push(&Transition {
                obs: &obs,
                hist: &hist,
                action: (k % 4) as u8,
                reward: -(k as f32) - 0.25,
                next_obs: &next,
                next_hist: &next_hist,
                terminated: k == 3,
                truncated: k == 4,
            });
        }
        assert_eq!(r.stored_bytes(), n * 2 * 64);
        let mut b = Batch::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let rows = r.sample(64, &mut rng, &mut b, Truncation::Terminal);
        assert_eq!(rows, 64);
        let values = r.codec().values().to_vec();
        for row in 0..rows {
            let k = b.picks[row];
            let x = &b.x[row * 52..(row + 1) * 52];
            let xn = &b.x_next[row * 52..(row + 1) * 52];
            for c in 0..49 {
                assert_eq!(x[c].to_bits(), values[(c + k) % 3].to_bits());
                assert_eq!(xn[c].to_bits(), values[(2 * c + k) % 3].to_bits());
            }
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&x[49..]), bits(&[odd[k % 3], k as f32, -(k as f32)]));
            assert_eq!(
                bits(&xn[49..]),
                bits(&[k as f32 + 0.5, odd[(k + 1) % 3], 7.0])
            );
            assert_eq!(b.actions[row], k % 4);
            assert_eq!(b.rewards[row], -(k as f32) - 0.25);
            assert_eq!(b.bootstrap[row], k != 3 && k != 4);
        }
        // every record was drawn
        let mut seen: Vec<usize> = b.picks[..rows].to_vec();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen, (0..n).collect::<Vec<_>>());
    }

    #[test]
    fn image_max_views_round_trip_bit_for_bit() {
        use worldgen::task::{Env, EnvConfig, ObservationScale, StartSampler};
        // Fig. 1 and a world with another path level, on the code's scale
        let fig1 = worldgen::WorldSpec::static_world().generate();
        let other = fig1.clone().with_path_level(128).unwrap();
        for scale in [ObservationScale::ImageMax, ObservationScale::Halves] {
            let mut r = Replay::new(&config(ReplayKind::Uniform, 100_000, 0.5), 49, 0);
            let mut views: Vec<Vec<f32>> = Vec::new();
            for world in [&fig1, &other] {
                let ec = EnvConfig {
                    observation: scale,
                    ..EnvConfig::default()
                };
                let mut env = Env::new(world, ec).unwrap();
                let sampler = StartSampler::new(world, 7, 0).unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(5);
                for e in 0..40 {
                    let mut obs = env.reset(sampler.sample(e, &mut rng)).unwrap().to_vec();
                    loop {
                        let a = worldgen::task::Action::from_index(rng.random_range(0..4));
                        let s = env.step(a);
                        let next = env.observation().to_vec();
                        let (mut o, mut n) = ([0u8; 49], [0u8; 49]);
                        r.encode(&obs, &mut o).unwrap();
                        r.encode(&next, &mut n).unwrap();
                        // the action byte numbers the transition within its view pair
                        r.push(&Transition {
                            obs: &o,
                            hist: &[],
                            action: 0,
                            reward: views.len() as f32,
                            next_obs: &n,
                            next_hist: &[],
                            terminated: s.terminated,
                            truncated: s.truncated,
                        });
                        views.push([obs.clone(), next.clone()].concat());
                        obs = next;
                        if s.done() {
                            break;
                        }
                    }
                }
            }
            let values = r.codec().values().to_vec();
            if scale == ObservationScale::ImageMax {
                // 0, 0.5, 1 to start with, then 150/255 and 128/255
                assert_eq!(values.len(), 5, "{values:?}");
                assert!(values.contains(&(150.0f32 / 255.0)));
                assert!(values.contains(&(128.0f32 / 255.0)));
            } else {
                assert_eq!(values, [0.0, 0.5, 1.0]);
            }
            let mut rng = ChaCha8Rng::seed_from_u64(6);
            let mut b = Batch::default();
            let mut checked = 0;
            for _ in 0..200 {
                assert_eq!(r.sample(32, &mut rng, &mut b, Truncation::Terminal), 32);
                for row in 0..32 {
                    let v = &views[b.rewards[row] as usize];
                    let bits = |x: &[f32]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&b.x[row * 49..(row + 1) * 49]), bits(&v[..49]));
                    assert_eq!(bits(&b.x_next[row * 49..(row + 1) * 49]), bits(&v[49..]));
                    checked += 1;
                }
            }
            assert_eq!(checked, 6400);
        }
        // NaN and a 257th distinct value are refused
        let mut c = ObsCodec::default();
        let mut out = [0u8; 1];
        assert!(matches!(
            c.encode(&[f32::NAN], &mut out),
            Err(Error::ObservationValue(_))
        ));
        for k in 0..253 {
            c.encode(&[2.0 + k as f32], &mut out).unwrap();
            assert_eq!(out[0] as usize, 3 + k);
        }
        assert!(c.encode(&[0.5], &mut out).is_ok());
        assert_eq!(out[0], 1);
        assert!(matches!(
            c.encode(&[-1.0], &mut out),
            Err(Error::ObservationValue(_))
        ));
    }

    #[test]
    fn filling_a_ring_never_moves_its_records() {
        // both sections of a proportional replay (capacity 1000: 500 each)
        // hold their records where the first one went, full and overwriting;
        // growing by doubling copied every record about twice per run
        let mut r = Replay::new(&config(ReplayKind::Proportional, 1000, 0.5), 2, 1);
        push_episode(&mut r, 1, 1.0, true);
        push_episode(&mut r, 1, 0.0, false);
        let at = |r: &Replay| {
            (
                r.rewarding.store.lines.as_ptr(),
                r.other.store.lines.as_ptr(),
            )
        };
        let first = at(&r);
        for _ in 0..7 {
            push_episode(&mut r, 100, 1.0, true);
            push_episode(&mut r, 100, 0.0, false);
            assert_eq!(at(&r), first);
        }
        assert_eq!(r.lens(), (500, 500));
        // a huge capacity reserves a bounded amount, and still works
        let mut big = Replay::new(&config(ReplayKind::Uniform, usize::MAX / 1024, 0.5), 2, 1);
        assert!(big.other.store.lines.capacity() <= RESERVE_MAX * big.other.store.lines_per);
        push_episode(&mut big, 3, 0.0, false);
        assert_eq!(big.lens(), (0, 3));
    }
}
