//! The `vsasim` binary: a thin shell over [`vsasim::cli`].

use std::process::ExitCode;

fn main() -> ExitCode {
    fixed_mmap_threshold();
    match vsasim::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Allocations of 256 kB and more (road tiles and segments, the damper tables' rows in
/// bulk, PNG bitmaps) mapped and unmapped on their own. glibc raises this threshold to
/// the size of every large block freed (up to 32 MB), after which the 6.4 MB road tiles
/// come from the heap and stay in the process when freed: a 30 s comfort run held 105 MB
/// where its heap peaked at 70 MB; with the threshold fixed, 88 MB, no slower (measured
/// with `/usr/bin/time`, and `MALLOC_MMAP_THRESHOLD_`, the same setting).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn fixed_mmap_threshold() {
    // SAFETY: `mallopt` only sets a tuning parameter of glibc's allocator; it is called
    // first in `main`, before any other thread exists.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 256 * 1024);
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn fixed_mmap_threshold() {}
