//! The process's allocator settings for runs that follow one another (a campaign's worker, a
//! `--controller all` run, the benches).
//!
//! Each run allocates a few MB (its trace: eleven columns of one value per control period;
//! the metrics' transform buffers) and frees them at its end. glibc's `malloc` gives freed
//! memory back to the kernel beyond a trim threshold of a few hundred KB, so the next run's
//! buffers are fresh pages again, and every 4 KiB page costs a page fault on first touch:
//! about 2 300 per 60 s run, measured with `perf stat -e page-faults` (2 600 for ten
//! runs with the settings below, 15 600 without). On a virtual machine those faults cost
//! several percent of the closed loop's time.
//!
//! [`keep_freed_memory`] keeps freed memory in the process for reuse instead: allocations up
//! to 32 MiB come from the heap, and the heap is trimmed only above 256 MiB free. The
//! process's resident size then stays at its high-water mark, which is one run's buffers
//! per worker thread.
//!
//! Another global allocator (mimalloc, jemalloc) would also keep freed memory, but each builds
//! a C library into the binary and purges freed pages after its own delay unless told not to;
//! two of glibc's parameters do what is needed here.

/// Largest allocation served from the heap (larger ones are their own mappings), bytes.
/// glibc's upper limit for the setting on 64-bit targets.
pub const HEAP_ALLOCATION_MAX_BYTES: i32 = 32 << 20;

/// Free memory at the top of the heap kept for reuse before it goes back to the kernel, bytes.
pub const KEPT_FREE_BYTES: i32 = 256 << 20;

/// Apply the settings above (glibc only; elsewhere the allocator's own policy stays). Call it
/// once at start-up, before any thread is spawned. Returns whether both settings took.
pub fn keep_freed_memory() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: `mallopt` only changes two of glibc's allocator parameters; the values are
        // within its documented ranges and nothing else runs yet.
        let (mmap, trim) = unsafe {
            (
                libc::mallopt(libc::M_MMAP_THRESHOLD, HEAP_ALLOCATION_MAX_BYTES),
                libc::mallopt(libc::M_TRIM_THRESHOLD, KEPT_FREE_BYTES),
            )
        };
        mmap == 1 && trim == 1
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        false
    }
}

#[cfg(test)]
mod tests {
    #[test]
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    fn glibc_takes_both_settings() {
        assert!(super::keep_freed_memory());
    }
}
