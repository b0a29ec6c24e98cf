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
use super::kernel::{Chunk, Rules, step_chunk};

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

/// Most steps in a row run on the calling thread alone after parallel steps stopped paying.
const MAX_SERIAL_RUN: u32 = 1024;

/// The worker threads of a batch: `threads − 1` of them, since the calling thread works too.
pub(super) struct Workers {
    pool: rayon::ThreadPool,
    threads: usize,
    /// Workers currently inside a spinner job.
    spinning: Arc<AtomicUsize>,
    /// Steps still to run on the calling thread alone.
    serial_left: u32,
    /// Length of the next run of serial steps if a parallel step does not pay again.
    backoff: u32,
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
            serial_left: 0,
            backoff: 1,
        })
    }

    /// Steps every sub-env of `all` (the whole batch), sharing the chunks between threads.
    ///
    /// On a machine with more runnable threads than cores, a worker is often preempted while
    /// it holds a chunk, and the step waits for it: then one thread is faster than two. So
    /// each parallel step compares its time with what the calling thread alone would have
    /// taken (from the rate at which it stepped its own chunks); when sharing did not pay,
    /// the next steps run on the calling thread only, for a run that doubles each time this
    /// happens again (up to [`MAX_SERIAL_RUN`]) and halves each time sharing pays. Which
    /// thread steps a sub-env never changes its result.
    pub fn step(&mut self, all: Chunk<'_>, w: usize, rules: &Rules, actions: &Actions<'_>) {
        if self.serial_left > 0 {
            self.serial_left -= 1;
            step_chunk(all, rules, actions);
            return;
        }
        let warm = self.spinning.load(Ordering::Acquire) == self.threads - 1;
        let n = all.len();
        let pieces = n.div_ceil(CHUNK).clamp(self.threads, MAX_CHUNKS);
        let size = n.div_ceil(pieces);
        let slots: [Mutex<Option<Chunk<'_>>>; MAX_CHUNKS] =
            std::array::from_fn(|_| Mutex::new(None));
        let mut count = 0;
        let mut rest = Some(all);
        while let Some(c) = rest.take() {
            let (head, tail) = if c.len() > size {
                let (h, t) = c.split_at(size, w);
                (h, Some(t))
            } else {
                (c, None)
            };
            if let Ok(mut slot) = slots[count].lock() {
                *slot = Some(head);
            }
            count += 1;
            rest = tail;
        }
        let next = AtomicUsize::new(0);
        let done = AtomicUsize::new(0);
        // Steps chunks until none is left; returns how many sub-envs this thread stepped.
        let work = || {
            let mut stepped = 0;
            loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= count {
                    break stepped;
                }
                // Counted even if the chunk panics, so that the caller's wait ends and the
                // scope passes the panic on.
                let _counted = Counted(&done);
                let chunk = slots[i].lock().ok().and_then(|mut s| s.take());
                if let Some(c) = chunk {
                    stepped += c.len();
                    step_chunk(c, rules, actions);
                }
            }
        };
        let start = Instant::now();
        let mut own = (0, Duration::ZERO);
        self.pool.in_place_scope(|s| {
            for _ in 1..self.threads {
                s.spawn(|_| {
                    work();
                });
            }
            own = (work(), start.elapsed());
            wait_for(&done, count);
        });
        let took = start.elapsed();
        let (mine, mine_took) = own;
        // A step that woke a sleeping worker is not judged: the next one will be warm.
        if warm && mine > 0 {
            let alone = mine_took.mul_f64(n as f64 / mine as f64);
            if took.mul_f64(1.1) >= alone {
                self.serial_left = self.backoff;
                self.backoff = (2 * self.backoff).min(MAX_SERIAL_RUN);
            } else {
                self.backoff = (self.backoff / 2).max(1);
            }
        }
        if self.serial_left == 0 {
            self.keep_warm();
        }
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
struct Counted<'a>(&'a AtomicUsize);

impl Drop for Counted<'_> {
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
