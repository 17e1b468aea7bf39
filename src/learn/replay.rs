//! A fixed-capacity replay buffer: a ring of transitions stored as flat
//! arrays (struct of arrays), with the episode each transition belongs to so
//! hindsight relabelling can look ahead within an episode.
//!
//! Nothing is allocated per transition: `push` writes into preallocated
//! rows, and `sample` fills a caller-owned [`Batch`].

use rand::Rng as _;

use crate::rng::Rng;

/// Shapes of the stored rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dims {
    pub observation: usize,
    pub goal: usize,
    /// 1 for discrete actions (stored as the index), n for continuous ones.
    pub action: usize,
}

/// One transition, as borrowed slices.
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    pub observation: &'a [f32],
    /// P(s'): the goal-space projection of the next state.
    pub achieved_next: &'a [f32],
    pub next_observation: &'a [f32],
    pub goal: &'a [f32],
    pub action: &'a [f32],
    pub reward: f32,
    /// The episode ended in a terminal state (not a truncation).
    pub terminal: bool,
}

/// A ring buffer of transitions.
#[derive(Clone, Debug)]
pub struct Replay {
    dims: Dims,
    capacity: usize,
    len: usize,
    /// Next row to write.
    head: usize,
    observation: Vec<f32>,
    next_observation: Vec<f32>,
    achieved_next: Vec<f32>,
    goal: Vec<f32>,
    action: Vec<f32>,
    reward: Vec<f32>,
    terminal: Vec<bool>,
    /// Per row: the global index of the episode's first and last transition
    /// (the last is updated while the episode runs).
    episode_start: Vec<u64>,
    episode_end: Vec<u64>,
    /// Global index of the next transition (rows are `index % capacity`).
    next_index: u64,
    current_start: u64,
}

/// `rows × width` zeros, or the reason they cannot be had: the size
/// overflows, or the allocator refuses (reserved fallibly, so a buffer too
/// large for the machine fails its job instead of aborting the process).
pub(crate) fn zeros<T: Clone + Default>(rows: usize, width: usize, what: &str) -> Result<Vec<T>, String> {
    let too_big = || {
        let bytes = (rows as f64) * (width as f64) * std::mem::size_of::<T>() as f64;
        format!("cannot allocate the {what}: {rows} rows x {width} values ({bytes:.3e} bytes)")
    };
    let n = rows.checked_mul(width).ok_or_else(too_big)?;
    // Reserve fallibly first: an allocator that cannot give this much says
    // so here instead of aborting. The buffer itself is then allocated
    // zeroed (calloc), so the pages of a ring that never fills are never
    // touched.
    let mut probe: Vec<T> = Vec::new();
    probe.try_reserve_exact(n).map_err(|_| too_big())?;
    drop(probe);
    Ok(vec![T::default(); n])
}

impl Replay {
    #[cfg(test)]
    pub fn new(dims: Dims, capacity: usize) -> Replay {
        match Replay::try_new(dims, capacity) {
            Ok(r) => r,
            Err(e) => panic!("{e}"),
        }
    }

    /// A ring of `capacity` transitions, every buffer reserved fallibly.
    pub fn try_new(dims: Dims, capacity: usize) -> Result<Replay, String> {
        let capacity = capacity.max(1);
        let what = "replay buffer";
        Ok(Replay {
            dims,
            capacity,
            len: 0,
            head: 0,
            observation: zeros(capacity, dims.observation, what)?,
            next_observation: zeros(capacity, dims.observation, what)?,
            achieved_next: zeros(capacity, dims.goal, what)?,
            goal: zeros(capacity, dims.goal, what)?,
            action: zeros(capacity, dims.action, what)?,
            reward: zeros(capacity, 1, what)?,
            terminal: zeros(capacity, 1, what)?,
            episode_start: zeros(capacity, 1, what)?,
            episode_end: zeros(capacity, 1, what)?,
            next_index: 0,
            current_start: 0,
        })
    }

    pub fn dims(&self) -> Dims {
        self.dims
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Store a transition of the running episode.
    ///
    /// # Panics
    /// If a slice has the wrong length (a caller bug, not user data).
    pub fn push(&mut self, t: Transition<'_>) {
        let d = self.dims;
        assert_eq!(t.observation.len(), d.observation, "observation length");
        assert_eq!(t.next_observation.len(), d.observation, "next observation length");
        assert_eq!(t.achieved_next.len(), d.goal, "achieved goal length");
        assert_eq!(t.goal.len(), d.goal, "goal length");
        assert_eq!(t.action.len(), d.action, "action length");
        let row = self.head;
        self.observation[row * d.observation..(row + 1) * d.observation].copy_from_slice(t.observation);
        self.next_observation[row * d.observation..(row + 1) * d.observation].copy_from_slice(t.next_observation);
        self.achieved_next[row * d.goal..(row + 1) * d.goal].copy_from_slice(t.achieved_next);
        self.goal[row * d.goal..(row + 1) * d.goal].copy_from_slice(t.goal);
        self.action[row * d.action..(row + 1) * d.action].copy_from_slice(t.action);
        self.reward[row] = t.reward;
        self.terminal[row] = t.terminal;
        self.episode_start[row] = self.current_start;
        self.episode_end[row] = self.next_index;
        self.next_index += 1;
        self.head = (self.head + 1) % self.capacity;
        self.len = (self.len + 1).min(self.capacity);
    }

    /// Close the running episode: later pushes start a new one, and every
    /// row of this episode learns where it ends.
    pub fn end_episode(&mut self) {
        let last = self.next_index.saturating_sub(1);
        let mut i = self.current_start.max(self.oldest());
        while i < self.next_index {
            let row = (i % self.capacity as u64) as usize;
            self.episode_end[row] = last;
            i += 1;
        }
        self.current_start = self.next_index;
    }

    /// Global index of the oldest stored transition.
    fn oldest(&self) -> u64 {
        self.next_index - self.len as u64
    }

    fn row_of(&self, index: u64) -> Option<usize> {
        (index >= self.oldest() && index < self.next_index).then_some((index % self.capacity as u64) as usize)
    }

    /// The stored achieved goal P(s') of global transition `index`, if still stored.
    pub fn achieved_at(&self, index: u64) -> Option<&[f32]> {
        let g = self.dims.goal;
        self.row_of(index).map(|r| &self.achieved_next[r * g..(r + 1) * g])
    }

    /// Draw `batch.size()` rows uniformly (with replacement) into `batch`,
    /// recording their global indices and episode bounds.
    pub fn sample(&self, batch: &mut Batch, rng: &mut Rng) {
        if self.len == 0 {
            batch.rows = 0;
            return;
        }
        let n = batch.capacity;
        for k in 0..n {
            let offset = rng.random_range(0..self.len) as u64;
            self.copy_row(batch, k, self.oldest() + offset);
        }
        batch.rows = n;
    }

    /// The stored episodes, as ranges of global transition indices (first,
    /// last; the oldest cut to what is still stored), in which some
    /// transition's achieved goal P(s') satisfies `related`.
    pub fn episodes_where(&self, related: &dyn Fn(&[f32]) -> bool) -> Vec<(u64, u64)> {
        let g = self.dims.goal;
        let mut out: Vec<(u64, u64)> = Vec::new();
        let mut index = self.oldest();
        while index < self.next_index {
            let row = (index % self.capacity as u64) as usize;
            let start = self.episode_start[row].max(self.oldest());
            let end = if self.episode_start[row] == self.current_start {
                self.next_index - 1
            } else {
                self.episode_end[row]
            };
            let hit = (index..=end).any(|i| {
                let r = (i % self.capacity as u64) as usize;
                related(&self.achieved_next[r * g..(r + 1) * g])
            });
            if hit {
                out.push((start, end));
            }
            index = end + 1;
        }
        out
    }

    /// Draw `batch.size()` rows uniformly (with replacement) from the
    /// episodes `ranges` (from [`Replay::episodes_where`]); from the whole
    /// buffer when they hold no stored row.
    pub fn sample_from(&self, ranges: &[(u64, u64)], batch: &mut Batch, rng: &mut Rng) {
        let lo = self.oldest();
        let mut ends = Vec::with_capacity(ranges.len());
        let mut total = 0u64;
        for &(a, b) in ranges {
            let (a, b) = (a.max(lo), b.min(self.next_index.saturating_sub(1)));
            if a <= b && self.len > 0 {
                total += b - a + 1;
                ends.push((total, a));
            }
        }
        if total == 0 {
            self.sample(batch, rng);
            return;
        }
        let n = batch.capacity;
        for k in 0..n {
            let offset = rng.random_range(0..total);
            // the first range whose cumulative end passes `offset`
            let at = ends.partition_point(|&(end, _)| end <= offset);
            let a = ends[at].1;
            let before = if at == 0 { 0 } else { ends[at - 1].0 };
            self.copy_row(batch, k, a + (offset - before));
        }
        batch.rows = n;
    }

    /// Copy global transition `index` into row `k` of `batch`.
    fn copy_row(&self, batch: &mut Batch, k: usize, index: u64) {
        let d = self.dims;
        {
            let row = (index % self.capacity as u64) as usize;
            batch.observation[k * d.observation..(k + 1) * d.observation]
                .copy_from_slice(&self.observation[row * d.observation..(row + 1) * d.observation]);
            batch.next_observation[k * d.observation..(k + 1) * d.observation]
                .copy_from_slice(&self.next_observation[row * d.observation..(row + 1) * d.observation]);
            batch.achieved_next[k * d.goal..(k + 1) * d.goal]
                .copy_from_slice(&self.achieved_next[row * d.goal..(row + 1) * d.goal]);
            batch.goal[k * d.goal..(k + 1) * d.goal].copy_from_slice(&self.goal[row * d.goal..(row + 1) * d.goal]);
            batch.action[k * d.action..(k + 1) * d.action]
                .copy_from_slice(&self.action[row * d.action..(row + 1) * d.action]);
            batch.reward[k] = self.reward[row];
            batch.terminal[k] = self.terminal[row];
            batch.index[k] = index;
            batch.episode_start[k] = self.episode_start[row];
            // The running episode ends, so far, at the newest transition.
            batch.episode_end[k] = if self.episode_start[row] == self.current_start {
                self.next_index - 1
            } else {
                self.episode_end[row]
            };
        }
    }
}

/// A minibatch, reused between updates.
#[derive(Clone, Debug)]
pub struct Batch {
    dims: Dims,
    capacity: usize,
    /// Rows filled by the last `sample` (0 when the buffer was empty).
    pub rows: usize,
    pub observation: Vec<f32>,
    pub next_observation: Vec<f32>,
    pub achieved_next: Vec<f32>,
    pub goal: Vec<f32>,
    pub action: Vec<f32>,
    pub reward: Vec<f32>,
    pub terminal: Vec<bool>,
    /// Global transition indices, for relabelling.
    pub index: Vec<u64>,
    /// Global index of the first and the last transition of each row's episode.
    pub episode_start: Vec<u64>,
    pub episode_end: Vec<u64>,
}

impl Batch {
    #[cfg(test)]
    pub fn new(dims: Dims, size: usize) -> Batch {
        match Batch::try_new(dims, size) {
            Ok(b) => b,
            Err(e) => panic!("{e}"),
        }
    }

    /// Room for a minibatch of `size` rows, reserved fallibly.
    pub fn try_new(dims: Dims, size: usize) -> Result<Batch, String> {
        let what = "minibatch";
        Ok(Batch {
            dims,
            capacity: size,
            rows: 0,
            observation: zeros(size, dims.observation, what)?,
            next_observation: zeros(size, dims.observation, what)?,
            achieved_next: zeros(size, dims.goal, what)?,
            goal: zeros(size, dims.goal, what)?,
            action: zeros(size, dims.action, what)?,
            reward: zeros(size, 1, what)?,
            terminal: zeros(size, 1, what)?,
            index: zeros(size, 1, what)?,
            episode_start: zeros(size, 1, what)?,
            episode_end: zeros(size, 1, what)?,
        })
    }

    pub fn size(&self) -> usize {
        self.capacity
    }

    pub fn dims(&self) -> Dims {
        self.dims
    }

    /// The goal of row `k`.
    pub fn goal_mut(&mut self, k: usize) -> &mut [f32] {
        let g = self.dims.goal;
        &mut self.goal[k * g..(k + 1) * g]
    }

    pub fn achieved_next_row(&self, k: usize) -> &[f32] {
        let g = self.dims.goal;
        &self.achieved_next[k * g..(k + 1) * g]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    pub(super) fn dims() -> Dims {
        Dims {
            observation: 2,
            goal: 2,
            action: 1,
        }
    }

    pub(super) fn push(buffer: &mut Replay, i: f32) {
        buffer.push(Transition {
            observation: &[i, 0.0],
            achieved_next: &[i + 1.0, 0.0],
            next_observation: &[i + 1.0, 0.0],
            goal: &[9.0, 9.0],
            action: &[i % 4.0],
            reward: -1.0,
            terminal: false,
        });
    }

    #[test]
    fn the_ring_keeps_the_newest_rows_and_episode_bounds() {
        let mut buffer = Replay::new(dims(), 5);
        for i in 0..3 {
            push(&mut buffer, i as f32);
        }
        buffer.end_episode();
        for i in 3..7 {
            push(&mut buffer, i as f32);
        }
        buffer.end_episode();
        assert_eq!(buffer.len(), 5);
        // Transitions 0 and 1 were overwritten; 2..7 remain.
        assert!(buffer.achieved_at(1).is_none());
        assert_eq!(buffer.achieved_at(2), Some(&[3.0, 0.0][..]));
        assert_eq!(buffer.achieved_at(6), Some(&[7.0, 0.0][..]));
        let mut batch = Batch::new(dims(), 64);
        buffer.sample(&mut batch, &mut Rng::seed_from_u64(1));
        assert_eq!(batch.rows, 64);
        for k in 0..64 {
            let i = batch.index[k];
            assert!((2..7).contains(&i), "sampled a stored transition: {i}");
            assert_eq!(batch.observation[2 * k], i as f32);
            let (start, end) = if i < 3 { (0, 2) } else { (3, 6) };
            assert_eq!(
                (batch.episode_start[k], batch.episode_end[k]),
                (start, end),
                "episode of transition {i}"
            );
        }
    }

    #[test]
    fn sampling_is_deterministic_under_a_seed_and_uniform() {
        let mut buffer = Replay::new(dims(), 100);
        for i in 0..100 {
            push(&mut buffer, i as f32);
        }
        let mut a = Batch::new(dims(), 100);
        let mut b = Batch::new(dims(), 100);
        buffer.sample(&mut a, &mut Rng::seed_from_u64(7));
        buffer.sample(&mut b, &mut Rng::seed_from_u64(7));
        assert_eq!(a.index, b.index);
        let mut counts = [0u32; 100];
        let mut rng = Rng::seed_from_u64(8);
        for _ in 0..1000 {
            buffer.sample(&mut a, &mut rng);
            for &i in &a.index {
                counts[i as usize] += 1;
            }
        }
        // 100,000 draws over 100 rows: each near 1,000.
        assert!(counts.iter().all(|&c| (850..1150).contains(&c)), "{counts:?}");
    }

    #[test]
    fn an_empty_buffer_samples_nothing() {
        let buffer = Replay::new(dims(), 10);
        let mut batch = Batch::new(dims(), 4);
        buffer.sample(&mut batch, &mut Rng::seed_from_u64(0));
        assert_eq!(batch.rows, 0);
    }
}

#[cfg(test)]
mod running {
    use super::tests::{dims, push};
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_running_episode_ends_at_the_newest_transition() {
        let dims = Dims {
            observation: 1,
            goal: 1,
            action: 1,
        };
        let mut buffer = Replay::new(dims, 10);
        for i in 0..4 {
            let v = [i as f32];
            buffer.push(Transition {
                observation: &v,
                achieved_next: &v,
                next_observation: &v,
                goal: &v,
                action: &v,
                reward: 0.0,
                terminal: false,
            });
        }
        let mut batch = Batch::new(dims, 16);
        buffer.sample(&mut batch, &mut Rng::seed_from_u64(3));
        assert!(batch.episode_end.iter().all(|&e| e == 3));
        assert!(batch.episode_start.iter().all(|&s| s == 0));
    }

    /// Eq. 6's related experience: the episodes with a transition whose
    /// P(s') satisfies the predicate, and draws from their rows only.
    #[test]
    fn related_episodes_are_found_and_only_their_rows_drawn() {
        // a ring of 10 over 14 pushes: episodes [0, 4), [4, 8), [8, 11), and
        // the running [11, 14); the first is cut to its stored rows (4..)
        let mut buffer = Replay::new(dims(), 10);
        for i in 0..14 {
            push(&mut buffer, i as f32);
            if [3, 7, 10].contains(&i) {
                buffer.end_episode();
            }
        }
        // P(s') = i + 1: 6 lies in episode [4, 8), 13 in the running one
        let related = |g: &[f32]| g[0] == 6.0 || g[0] == 13.0;
        let ranges = buffer.episodes_where(&related);
        assert_eq!(ranges, vec![(4, 7), (11, 13)]);
        assert_eq!(
            buffer.episodes_where(&|g: &[f32]| g[0] == 2.0),
            vec![],
            "episode 0's rows are gone"
        );
        let mut batch = Batch::new(dims(), 400);
        buffer.sample_from(&ranges, &mut batch, &mut Rng::seed_from_u64(1));
        let mut seen = [0usize; 14];
        for &i in &batch.index {
            seen[i as usize] += 1;
        }
        let drawn: Vec<usize> = (0..14).filter(|&i| seen[i] > 0).collect();
        assert_eq!(drawn, vec![4, 5, 6, 7, 11, 12, 13], "every related row, and only those");
        for k in 0..batch.rows {
            assert_eq!(batch.observation[k * 2], batch.index[k] as f32, "row {k} copied whole");
        }
        // no related row: the whole buffer
        buffer.sample_from(&[], &mut batch, &mut Rng::seed_from_u64(1));
        assert!(batch.index.iter().any(|&i| i < 4 || (8..11).contains(&i)));
    }
}
