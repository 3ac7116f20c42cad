//! Runs a test's simulations on a thread pool of its own, one thread wide. The tests run two
//! at a time (one binary, `tests/main.rs`), and two simulations sharing the global pool's two
//! threads wait on each other's stolen work (and on the futex round trips of handing it
//! over); on one thread each, the two keep both cores busy without waiting. The results are
//! the same on any thread count (`determinism.rs`).

/// `f`, run on a pool of one thread.
pub fn on_one_thread<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a pool of one thread")
        .install(f)
}
