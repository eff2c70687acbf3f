//! Parallel solving on rayon pools (std only): independent batches of targets, and the pool
//! of a given thread count that every parallel part of the crate and the bindings runs on.

use std::vec::Vec;

use nalgebra::Vector3;

use crate::{Config, IkOptions, IkResult, Robot};

/// Points per parallel task when packing or scheduling results: large enough that a task
/// outweighs rayon's scheduling, small enough that two cores share a 10 000-point path.
pub const CHUNK_POINTS: usize = 1024;

/// Fewest targets per parallel task of [`Robot::solve_batch`]: one solve takes a few µs, a
/// rayon task split about 1 µs, so smaller tasks would cost more than they share.
const BATCH_MIN_TARGETS_PER_TASK: usize = 64;

impl<const N: usize> Robot<N> {
    /// Solves every target (mm) independently from `q0` or the straight robot, in parallel
    /// on `threads` threads (all cores when `None`). Each result equals what
    /// [`solve`](Self::solve) returns for that target alone, whatever the thread count.
    pub fn solve_batch(
        &self,
        targets: &[Vector3<f64>],
        q0: Option<&Config<N>>,
        options: &IkOptions,
        threads: Option<usize>,
    ) -> Vec<IkResult<N>> {
        use rayon::prelude::*;
        on_threads(threads, || {
            targets
                .par_iter()
                .with_min_len(BATCH_MIN_TARGETS_PER_TASK)
                .map(|p| self.solve(p, q0, options))
                .collect()
        })
    }
}

/// Runs `f` on a rayon pool of `threads` threads (rayon's global pool when `None`), so
/// that every parallel part of `f` uses that many. A count above the machine's cores is
/// clamped to them (the answers do not depend on the count); pools are built once per
/// count and kept, so at most one per core count. If one cannot be built, `f` runs on the
/// global pool.
pub fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
    use std::sync::{Arc, Mutex, OnceLock};
    /// The pools built so far, by thread count.
    type Pools = Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>>;
    static POOLS: OnceLock<Pools> = OnceLock::new();
    // More threads than cores cannot help (the answers do not depend on the count), so the
    // count is clamped to the cores: the cache then holds at most one pool per core count.
    // Looked up once: on Linux it reads the cgroup quota files.
    static CORES: OnceLock<usize> = OnceLock::new();
    let cores =
        || *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, usize::from));
    let Some(t) = threads.map(|t| t.clamp(1, cores())) else {
        // On a worker of the global pool, like `install` below: the parallel parts of `f`
        // are then queued inside the pool instead of each being sent in from outside.
        return rayon::scope(|_| f());
    };
    let pool = {
        let mut pools = POOLS
            .get_or_init(Default::default)
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        match pools.iter().find(|(n, _)| *n == t) {
            Some((_, p)) => Some(p.clone()),
            None => rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .ok()
                .map(|p| {
                    let p = Arc::new(p);
                    pools.push((t, p.clone()));
                    p
                }),
        }
    };
    match pool {
        Some(p) => p.install(f),
        None => rayon::scope(|_| f()),
    }
}
