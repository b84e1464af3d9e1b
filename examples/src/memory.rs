//! Allocator tuning for frame loops.
//!
//! Each frame of `beobot pipeline` allocates and frees a few megabytes of planes (pyramids,
//! maps, edge buffers). With glibc's defaults, blocks above the 128 KiB mmap threshold are
//! unmapped on free and the heap top is trimmed, so the next frame faults the same memory
//! back in: about 400 page faults, 0.5 ms, per 320×240 frame on the development machine. Real-
//! time loops keep their memory instead; so does this binary, by raising both thresholds once
//! at start-up. The libraries never touch the allocator.

/// Keeps freed memory in the process (glibc only; a no-op elsewhere).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub(crate) fn retain_freed_memory() {
    // 32 MiB is glibc's largest mmap threshold on 64-bit; trimming above 512 MiB of free top.
    const MMAP_THRESHOLD: libc::c_int = 32 << 20;
    const TRIM_THRESHOLD: libc::c_int = 512 << 20;
    // SAFETY: mallopt only sets allocator parameters and is called once from `main` before
    // any other thread exists; its return value (0 = rejected) needs no handling, as the
    // defaults remain valid.
    #[allow(unsafe_code)]
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
    }
}

/// Keeps freed memory in the process (glibc only; a no-op elsewhere).
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub(crate) fn retain_freed_memory() {}
