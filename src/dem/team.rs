//! A team of threads for the DEM's parallel passes.
//!
//! A DEM step of 1681 disks takes about 50 µs; a general-purpose pool (rayon) wakes its sleeping
//! threads for each parallel region in 10–20 µs, more than the work it saves (measured: two
//! threads ran at half the speed of one). A [`Team`] keeps T − 1 workers waiting for the next
//! job — spinning for a while, then parked — so a job costs a few hundred nanoseconds. Every
//! member runs the job with its index `0..T` (index 0 on the calling thread), and
//! [`Team::run`] returns when all are done: one barrier per pass.
//!
//! Which member computes what never changes a result: the passes write disjoint parts and every
//! sum is taken in a fixed order (see [`super::State::compute_forces`]).
//!
//! # Safety
//! A job is a `&(dyn Fn(usize) + Sync)` borrowed for the duration of [`Team::run`] only. It is
//! published to the workers through a raw pointer stored before the generation counter is
//! bumped (release) and read after a worker sees the new generation (acquire); `run` does not
//! return before every worker has finished the job (the `pending` counter, release/acquire), so
//! no worker touches the pointer after the borrow ends. A panic inside a job is caught on the
//! worker and re-raised on the caller after the barrier.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;

/// Spins before a waiting worker parks (about 50 µs).
const SPINS: u32 = 20_000;

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    size: usize,
    generation: AtomicU64,
    pending: AtomicUsize,
    job: UnsafeCell<Option<Job>>,
    panicked: AtomicBool,
    stop: AtomicBool,
    parked: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is written only by the thread inside `run` (which holds `run_lock`) before the
// release store of `generation`, and read by workers after their acquire load of it; see the
// module docs.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// T threads (the caller and T − 1 workers) that run jobs together.
pub struct Team {
    shared: Arc<Shared>,
    workers: Vec<JoinHandle<()>>,
    run_lock: Mutex<()>,
}

impl Team {
    /// A team of `size` ≥ 1 members (`size − 1` new threads).
    pub fn new(size: usize) -> Team {
        let size = size.max(1);
        let shared = Arc::new(Shared {
            size,
            generation: AtomicU64::new(0),
            pending: AtomicUsize::new(0),
            job: UnsafeCell::new(None),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            parked: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let workers = (1..size)
            .map(|index| {
                let s = shared.clone();
                std::thread::Builder::new()
                    .name(format!("hyperstat-dem-{index}"))
                    .spawn(move || worker(&s, index))
                    .expect("a DEM worker thread")
            })
            .collect();
        Team {
            shared,
            workers,
            run_lock: Mutex::new(()),
        }
    }

    /// Number of members.
    pub fn size(&self) -> usize {
        self.shared.size
    }

    /// Run `job(k)` for every member k, k = 0 on this thread; return when all are done.
    pub fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        if s.size == 1 {
            job(0);
            return;
        }
        let _guard = self.run_lock.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the borrow of `job` outlives every use by the workers (we wait for them below);
        // erasing its lifetime to store it is sound for that span.
        let ptr: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job) };
        unsafe { *s.job.get() = Some(ptr) };
        s.pending.store(s.size - 1, Ordering::SeqCst);
        s.generation.fetch_add(1, Ordering::SeqCst);
        if s.parked.load(Ordering::SeqCst) > 0 {
            let _l = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let mine = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(0)));
        while s.pending.load(Ordering::Acquire) != 0 {
            std::hint::spin_loop();
        }
        unsafe { *s.job.get() = None };
        if let Err(p) = mine {
            std::panic::resume_unwind(p);
        }
        if s.panicked.swap(false, Ordering::SeqCst) {
            panic!("a DEM worker thread panicked");
        }
    }
}

fn worker(s: &Shared, index: usize) {
    let mut seen = 0u64;
    loop {
        let mut spins = 0u32;
        loop {
            let g = s.generation.load(Ordering::Acquire);
            if g != seen {
                seen = g;
                break;
            }
            if s.stop.load(Ordering::Acquire) {
                return;
            }
            spins += 1;
            if spins < SPINS {
                std::hint::spin_loop();
                continue;
            }
            let mut l = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.parked.fetch_add(1, Ordering::SeqCst);
            while s.generation.load(Ordering::SeqCst) == seen && !s.stop.load(Ordering::SeqCst) {
                l = s.wake.wait(l).unwrap_or_else(|e| e.into_inner());
            }
            s.parked.fetch_sub(1, Ordering::SeqCst);
            drop(l);
            spins = 0;
        }
        if s.stop.load(Ordering::Acquire) {
            return;
        }
        // SAFETY: a new generation was published with a job that stays alive until `pending`
        // reaches zero.
        let job = unsafe { (*s.job.get()).expect("a published job") };
        let job: &(dyn Fn(usize) + Sync) = unsafe { &*job };
        if std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| job(index))).is_err() {
            s.panicked.store(true, Ordering::SeqCst);
        }
        s.pending.fetch_sub(1, Ordering::Release);
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        {
            let _l = self.shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

/// The range of items of member `k` of `t` for `n` items: contiguous, in order.
pub fn share(n: usize, k: usize, t: usize) -> std::ops::Range<usize> {
    (n * k / t)..(n * (k + 1) / t)
}

/// A slice cut into the `t` contiguous parts of [`share`], each behind its own (uncontended)
/// lock, so that member k can take part k mutably in safe code.
pub fn parts<T>(mut s: &mut [T], t: usize) -> Vec<Mutex<&mut [T]>> {
    let n = s.len();
    let mut out = Vec::with_capacity(t);
    for k in 0..t {
        let (a, b) = s.split_at_mut(share(n, k, t).len());
        out.push(Mutex::new(a));
        s = b;
    }
    out
}

/// A slice cut at `bounds` (increasing, from 0 to its length; t + 1 of them for t parts), each
/// part behind its own (uncontended) lock.
pub fn parts_at<'a, T>(mut s: &'a mut [T], bounds: &[usize]) -> Vec<Mutex<&'a mut [T]>> {
    let mut out = Vec::with_capacity(bounds.len().saturating_sub(1));
    for w in bounds.windows(2) {
        let (a, b) = s.split_at_mut(w[1] - w[0]);
        out.push(Mutex::new(a));
        s = b;
    }
    out
}

/// One team per size, made once and kept for the process.
pub fn team(size: usize) -> &'static Team {
    use std::collections::HashMap;
    use std::sync::OnceLock;
    static TEAMS: OnceLock<Mutex<HashMap<usize, &'static Team>>> = OnceLock::new();
    let mut m = TEAMS
        .get_or_init(Default::default)
        .lock()
        .unwrap_or_else(|e| e.into_inner());
    m.entry(size)
        .or_insert_with(|| Box::leak(Box::new(Team::new(size))))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every member runs each job once, with its own index, and `run` waits for all.
    #[test]
    fn every_member_runs_each_job_once() {
        let t = Team::new(3);
        let hits: Vec<AtomicUsize> = (0..3).map(|_| AtomicUsize::new(0)).collect();
        for _ in 0..1000 {
            t.run(&|k| {
                hits[k].fetch_add(1, Ordering::Relaxed);
            });
        }
        for h in &hits {
            assert_eq!(h.load(Ordering::Relaxed), 1000);
        }
        // After parking (no job for a while) the workers still wake up.
        std::thread::sleep(std::time::Duration::from_millis(200));
        t.run(&|k| {
            hits[k].fetch_add(1, Ordering::Relaxed);
        });
        assert!(hits.iter().all(|h| h.load(Ordering::Relaxed) == 1001));
    }

    #[test]
    fn shares_cover_the_items_in_order() {
        for (n, t) in [(10, 3), (0, 2), (7, 7), (5, 8)] {
            let v: Vec<usize> = (0..t).flat_map(|k| share(n, k, t)).collect();
            assert_eq!(v, (0..n).collect::<Vec<_>>());
        }
    }
}
