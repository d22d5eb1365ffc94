//! Helpers shared by the reliability integration tests.

/// Runs `f` on a local rayon pool of `threads` threads (for the same-seed, any-thread-count
/// checks).
pub fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a local rayon pool")
        .install(f)
}
