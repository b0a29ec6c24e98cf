//! Sharing one step of a large batch between the calling thread and the batch's workers.
//!
//! The batch is cut into chunks that every thread takes in turn from a shared counter, so a
//! thread that starts late costs little: the others take its share. The calling thread
//! works too and then spins briefly until the last chunk is done: blocking at once would
//! leave it to be woken by the kernel, which in a VM can cost as much as the whole step of
//! a few thousand sub-envs. Between steps each worker stays in a spinner job that runs the
//! next step's work as soon as it is posted, for up to [`SPIN`] after its last work; only
//! then does it fall asleep, so an RL loop that steps every few microseconds never pays for
//! waking it. Nothing in a step depends on which thread ran which chunk.

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use super::Actions;
use super::kernel::{Chunk, SharedSettings, step_chunk};

/// Sub-envs per chunk: a few microseconds of work, small enough to balance two threads at
/// a few thousand sub-envs.
const CHUNK: usize = 256;
/// Most chunks a step is cut into (larger batches get larger chunks).
const MAX_CHUNKS: usize = 64;
/// How long a worker keeps spinning after its last piece of work before it may sleep: longer
/// than the gap between the steps of a tight RL loop, short enough not to hold a core for
/// long once stepping stops.
const SPIN: Duration = Duration::from_micros(200);
/// How long the calling thread spins for the last chunk (a few chunks' worth of work)
/// before it blocks.
const WAIT_SPIN: Duration = Duration::from_micros(30);

/// Steps over which the cost of a way of stepping is measured.
const WINDOW: u32 = 32;
/// Steps between two measurements of the way not in use.
const EXPLORE_EVERY: u32 = 2048;

/// How a step runs: on the calling thread alone, or shared with the workers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Serial = 0,
    Shared = 1,
}

impl Mode {
    const fn other(self) -> Self {
        match self {
            Mode::Serial => Mode::Shared,
            Mode::Shared => Mode::Serial,
        }
    }
}

/// Chooses between stepping on one thread and sharing the step, from what each has cost.
///
/// On a machine with more runnable threads than cores (other work running), a worker is
/// often preempted while it holds a chunk, and the step then waits for it, sometimes for a
/// whole time slice of several milliseconds: one thread is faster than two. Which one is
/// faster changes as other work comes and goes, so the chooser measures: the wall time of
/// every step, stalls included, summed over windows of [`WINDOW`] steps. It keeps the way
/// in use while that is the cheaper of the two last measured, and every [`EXPLORE_EVERY`]
/// steps measures the other way for one window and keeps the cheaper. A cost of a few
/// percent at worst, and a machine whose load changed is noticed within a fraction of a
/// second.
#[derive(Debug)]
struct Chooser {
    mode: Mode,
    /// Last measured wall time per step of each way (s); `None` before the first.
    cost: [Option<f64>; 2],
    /// Time and steps of the current window.
    window: (Duration, u32),
    /// Steps since the other way was last measured.
    since_explore: u32,
    /// The current window measures the way not normally in use.
    exploring: bool,
}

impl Chooser {
    const fn new() -> Self {
        Self {
            mode: Mode::Shared,
            cost: [None, None],
            window: (Duration::ZERO, 0),
            since_explore: 0,
            exploring: false,
        }
    }

    /// Records that a step in the current way took `took`, and picks the way of the next.
    fn record(&mut self, took: Duration) {
        self.window.0 += took;
        self.window.1 += 1;
        if self.window.1 < WINDOW {
            return;
        }
        let per_step = self.window.0.as_secs_f64() / f64::from(self.window.1);
        self.window = (Duration::ZERO, 0);
        self.cost[self.mode as usize] = Some(per_step);
        self.since_explore += WINDOW;
        let other = self.mode.other();
        let cheaper = |a: Mode, b: Mode| match (self.cost[a as usize], self.cost[b as usize]) {
            (Some(x), Some(y)) => x <= y,
            _ => true,
        };
        if self.exploring {
            // Both ways freshly measured: keep the cheaper.
            self.exploring = false;
            if cheaper(other, self.mode) {
                self.mode = other;
            }
        } else if self.cost[other as usize].is_none() || self.since_explore >= EXPLORE_EVERY {
            self.exploring = true;
            self.since_explore = 0;
            self.mode = other;
        } else if !cheaper(self.mode, other) {
            self.mode = other;
        }
    }
}

/// The worker threads of a batch: `threads − 1` of them, since the calling thread works too.
pub(super) struct Workers {
    pool: rayon::ThreadPool,
    threads: usize,
    /// Workers currently inside a spinner job.
    spinning: Arc<AtomicUsize>,
    chooser: Chooser,
}

impl Workers {
    /// `threads` ≥ 2 threads in all, the caller included.
    pub fn new(threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads - 1)
            .thread_name(|i| format!("twolink-batch-{i}"))
            .build()?;
        Ok(Self {
            pool,
            threads,
            spinning: Arc::new(AtomicUsize::new(0)),
            chooser: Chooser::new(),
        })
    }

    /// Steps every sub-env of `all` (the whole batch): on the calling thread alone or
    /// shared with the workers, as the [`Chooser`] finds cheaper. Which thread steps a
    /// sub-env never changes its result.
    pub fn step(&mut self, all: Chunk<'_>, shared: &SharedSettings, actions: &Actions<'_>) {
        let start = Instant::now();
        match self.chooser.mode {
            Mode::Serial => step_chunk(all, shared, actions),
            Mode::Shared => self.share(all, shared, actions),
        }
        self.chooser.record(start.elapsed());
        if self.chooser.mode == Mode::Shared {
            self.keep_warm();
        }
    }

    /// One step shared between the calling thread and the workers.
    fn share(&self, all: Chunk<'_>, shared: &SharedSettings, actions: &Actions<'_>) {
        let n = all.len();
        // At least one chunk per thread, but never more than the slots: with more threads
        // than slots (a machine with more than `MAX_CHUNKS` CPUs) the extra workers find
        // no chunk left and return at once.
        let pieces = n.div_ceil(CHUNK).max(self.threads).min(MAX_CHUNKS);
        let size = n.div_ceil(pieces);
        let slots: [Mutex<Option<Chunk<'_>>>; MAX_CHUNKS] =
            std::array::from_fn(|_| Mutex::new(None));
        let mut count = 0;
        let mut rest = Some(all);
        while let Some(mut head) = rest.take() {
            rest = (head.len() > size).then(|| head.split_off(size, shared.width));
            if let Ok(mut slot) = slots[count].lock() {
                *slot = Some(head);
            }
            count += 1;
        }
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        let work = || {
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= count {
                    break;
                }
                // Counted even if the chunk panics, so that the caller's wait ends and the
                // scope passes the panic on.
                let _counted = CountOnDrop(&done);
                let chunk = slots[i].lock().ok().and_then(|mut s| s.take());
                if let Some(c) = chunk {
                    step_chunk(c, shared, actions);
                }
            }
        };
        self.pool.in_place_scope(|s| {
            for _ in 1..self.threads {
                s.spawn(|_| work());
            }
            work();
            wait_for(&done, count);
        });
    }

    /// Makes sure every worker is in a spinner job, ready for the next step.
    fn keep_warm(&self) {
        let workers = self.threads - 1;
        while self.spinning.load(Ordering::Acquire) < workers {
            self.spinning.fetch_add(1, Ordering::AcqRel);
            let spinning = Arc::clone(&self.spinning);
            self.pool.spawn(move || spin(&spinning));
        }
    }
}

/// Adds one to a counter when dropped.
struct CountOnDrop<'a>(&'a AtomicUsize);

impl Drop for CountOnDrop<'_> {
    fn drop(&mut self) {
        self.0.fetch_add(1, Ordering::Release);
    }
}

/// Spins until `count` chunks are done, for at most [`WAIT_SPIN`]; after that the caller
/// blocks at the end of the scope instead, which frees its CPU for a worker that was
/// preempted (on a machine with more runnable threads than cores, spinning on would only
/// keep that worker off the CPU).
fn wait_for(done: &AtomicUsize, count: usize) {
    let start = Instant::now();
    while done.load(Ordering::Acquire) < count {
        for _ in 0..32 {
            std::hint::spin_loop();
        }
        if start.elapsed() >= WAIT_SPIN {
            return;
        }
    }
}

/// A worker's idle loop between steps: runs any work posted to the pool (the next step's
/// share) and leaves [`SPIN`] after the last piece of work.
fn spin(spinning: &AtomicUsize) {
    let mut last_work = Instant::now();
    loop {
        match rayon::yield_now() {
            Some(rayon::Yield::Executed) => last_work = Instant::now(),
            Some(rayon::Yield::Idle) => {
                std::hint::spin_loop();
                if last_work.elapsed() >= SPIN {
                    break;
                }
            }
            None => break,
        }
    }
    spinning.fetch_sub(1, Ordering::AcqRel);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `steps` steps whose wall time is `cost(mode, step)` (µs) and returns the share
    /// of them that ran shared.
    fn shared_share(steps: u32, cost: impl Fn(Mode, u32) -> u64) -> f64 {
        let mut c = Chooser::new();
        let mut shared = 0;
        for t in 0..steps {
            let mode = c.mode;
            shared += u32::from(mode == Mode::Shared);
            c.record(Duration::from_micros(cost(mode, t)));
        }
        f64::from(shared) / f64::from(steps)
    }

    #[test]
    fn sharing_is_kept_while_it_pays_and_dropped_when_workers_stall() {
        // An idle machine: sharing halves the step.
        let idle = shared_share(100_000, |m, _| if m == Mode::Shared { 35 } else { 70 });
        assert!(idle > 0.97, "{idle}");
        // A busy machine: shared steps are faster, except that one in 50 stalls for 8 ms.
        let busy = shared_share(100_000, |m, t| match m {
            Mode::Shared if t % 50 == 7 => 8000,
            Mode::Shared => 35,
            Mode::Serial => 70,
        });
        assert!(busy < 0.05, "{busy}");
        // The load goes away half way through: sharing is taken up again.
        let late = shared_share(100_000, |m, t| match m {
            Mode::Shared if t < 50_000 && t % 50 == 7 => 8000,
            Mode::Shared => 35,
            Mode::Serial => 70,
        });
        assert!((0.45..0.52).contains(&late), "{late}");
    }
}
