//! A tiny fork-join pool whose workers spin briefly before sleeping.
//!
//! Stepping a few MuJoCo envs takes tens to hundreds of microseconds, about as long as waking a
//! sleeping thread takes on a virtual machine, so a pool that parks its workers between steps
//! (as rayon's does) loses most of the parallel gain: measured here, 2 hoppers on 2 threads ran
//! at 0.9× the speed of 1 thread with a rayon pool, 1.5× with this one. Workers spin for up to
//! [`SPIN`] after each job before parking, and the calling thread takes a share of the work.
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering::SeqCst};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle worker spins before it parks.
pub const SPIN: Duration = Duration::from_micros(500);

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    generation: AtomicU64,
    finished: AtomicUsize,
    shutdown: AtomicBool,
    sleeping: Vec<AtomicBool>,
    /// The current job; valid while a generation is running (see [`ForkJoin::run`]).
    job: Mutex<Option<SendJob>>,
}

#[derive(Clone, Copy)]
struct SendJob(Job);
// SAFETY: the pointee is `Sync` and outlives every use (run() waits for all workers).
unsafe impl Send for SendJob {}

/// `threads` threads in all: the caller plus `threads − 1` workers.
pub struct ForkJoin {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
}

impl ForkJoin {
    /// A pool for `threads` threads (at least 1); the caller counts as one.
    pub fn new(threads: usize) -> std::io::Result<Self> {
        let n = threads.max(1) - 1;
        let shared = Arc::new(Shared {
            generation: AtomicU64::new(0),
            finished: AtomicUsize::new(0),
            shutdown: AtomicBool::new(false),
            sleeping: (0..n).map(|_| AtomicBool::new(false)).collect(),
            job: Mutex::new(None),
        });
        let workers = (0..n)
            .map(|i| {
                let s = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("irgail-worker-{}", i + 1))
                    .spawn(move || worker(&s, i))
            })
            .collect::<std::io::Result<Vec<_>>>()?;
        Ok(Self { shared, workers })
    }

    /// Number of threads, the caller included.
    pub fn threads(&self) -> usize {
        self.workers.len() + 1
    }

    /// Runs `f(0)` on the calling thread and `f(1)`, …, `f(threads − 1)` on the workers, and
    /// returns when all have finished.
    pub fn run(&self, f: &(dyn Fn(usize) + Sync)) {
        if self.workers.is_empty() {
            return f(0);
        }
        let s = &self.shared;
        // SAFETY: only the lifetime is erased; the job is cleared before this function returns
        // and no worker touches it after counting itself finished.
        let job: Job = unsafe {
            std::mem::transmute::<&(dyn Fn(usize) + Sync), &'static (dyn Fn(usize) + Sync)>(f)
        };
        *s.job.lock().expect("job lock") = Some(SendJob(job));
        s.finished.store(0, SeqCst);
        s.generation.fetch_add(1, SeqCst);
        for (i, sleeping) in s.sleeping.iter().enumerate() {
            if sleeping.load(SeqCst) {
                self.workers[i].thread().unpark();
            }
        }
        f(0);
        let start = Instant::now();
        while s.finished.load(SeqCst) < self.workers.len() {
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        *s.job.lock().expect("job lock") = None;
    }
}

/// Runs `first` on the pool's first worker and `second` on the calling thread when `pool` has
/// two threads or more, else `first` then `second` on the calling thread; returns both results.
/// A panic in either is passed on to the caller once both have finished (a worker that
/// panicked inside [`ForkJoin::run`] would never count itself finished).
pub fn both<A: Send, B: Send>(
    pool: Option<&ForkJoin>,
    first: impl FnOnce() -> A + Send,
    second: impl FnOnce() -> B + Send,
) -> (A, B) {
    let Some(pool) = pool.filter(|p| p.threads() >= 2) else {
        return (first(), second());
    };
    type Slot<R> = Mutex<Option<std::thread::Result<R>>>;
    fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
        m.lock().unwrap_or_else(|e| e.into_inner())
    }
    let jobs = Mutex::new((Some(first), Some(second)));
    let (a, b): (Slot<A>, Slot<B>) = (Mutex::new(None), Mutex::new(None));
    pool.run(&|i| match i {
        1 => {
            let f = lock(&jobs).0.take();
            *lock(&a) = f.map(|f| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        }
        0 => {
            let f = lock(&jobs).1.take();
            *lock(&b) = f.map(|f| std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)));
        }
        _ => {}
    });
    let ran = "both halves ran";
    let a = a
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .expect(ran);
    let b = b
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .expect(ran);
    let a = a.unwrap_or_else(|p| std::panic::resume_unwind(p));
    let b = b.unwrap_or_else(|p| std::panic::resume_unwind(p));
    (a, b)
}

fn worker(s: &Shared, index: usize) {
    let mut seen = 0u64;
    loop {
        // Wait for a new generation: spin first, then park.
        let start = Instant::now();
        loop {
            if s.shutdown.load(SeqCst) {
                return;
            }
            let g = s.generation.load(SeqCst);
            if g != seen {
                seen = g;
                break;
            }
            if start.elapsed() < SPIN {
                std::hint::spin_loop();
                continue;
            }
            s.sleeping[index].store(true, SeqCst);
            if s.generation.load(SeqCst) == seen && !s.shutdown.load(SeqCst) {
                std::thread::park();
            }
            s.sleeping[index].store(false, SeqCst);
        }
        let job = s
            .job
            .lock()
            .expect("job lock")
            .expect("a job is set while a generation runs");
        // SAFETY: see `run`: the job outlives this call.
        unsafe { (*job.0)(index + 1) };
        s.finished.fetch_add(1, SeqCst);
    }
}

impl Drop for ForkJoin {
    fn drop(&mut self) {
        self.shared.shutdown.store(true, SeqCst);
        for w in &self.workers {
            w.thread().unpark();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_index_runs_once_per_call() {
        let pool = ForkJoin::new(3).unwrap();
        let hits: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        for round in 0..200 {
            if round % 50 == 0 {
                // Let the workers fall asleep sometimes, to exercise the wake-up path.
                std::thread::sleep(SPIN * 3);
            }
            pool.run(&|i| {
                hits[i].fetch_add(1, SeqCst);
            });
        }
        assert!(hits.iter().all(|h| h.load(SeqCst) == 200));
    }

    #[test]
    fn both_runs_the_two_halves_on_two_threads_or_in_order_without_a_pool() {
        let pool = ForkJoin::new(2).unwrap();
        let caller = std::thread::current().id();
        let (first, second) = both(
            Some(&pool),
            || (std::thread::current().id(), 2 + 3),
            || (std::thread::current().id(), 7 * 6),
        );
        assert_eq!((first.1, second.1), (5, 42));
        assert_ne!(first.0, caller, "the first half runs on the worker");
        assert_eq!(second.0, caller, "the second half runs on the caller");
        let order = Mutex::new(Vec::new());
        let (x, y) = both(
            None,
            || order.lock().unwrap().push("first"),
            || order.lock().unwrap().push("second"),
        );
        assert_eq!((x, y), ((), ()));
        assert_eq!(*order.lock().unwrap(), ["first", "second"]);
    }

    #[test]
    fn a_panic_in_either_half_reaches_the_caller_and_the_pool_still_works() {
        let pool = ForkJoin::new(2).unwrap();
        for worker_panics in [true, false] {
            let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                both(
                    Some(&pool),
                    || assert!(!worker_panics, "first half"),
                    || assert!(worker_panics, "second half"),
                )
            }));
            let msg = caught.expect_err("the panic is passed on");
            let msg = msg
                .downcast_ref::<&str>()
                .map(|m| m.to_string())
                .or_else(|| msg.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            let half = if worker_panics {
                "first half"
            } else {
                "second half"
            };
            assert!(msg.contains(half), "{msg}");
        }
        assert_eq!(both(Some(&pool), || 1, || 2), (1, 2));
    }
}
