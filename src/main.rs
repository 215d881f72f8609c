//! The `pardyn` command: a thin layer over the library (see `cli/`).

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed pipe would panic; a
    // command-line tool should end quietly as the pipe's reader asked.
    #[cfg(unix)]
    // SAFETY: called first thing, before any thread exists; SIG_DFL is a
    // valid disposition for SIGPIPE.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // glibc serves blocks above 128 KiB with their own mmap and unmaps
    // them on free: a chunk's buffers (a few hundred KiB, made and dropped
    // thousands of times a second, and anew for each variant of a design
    // study) then cost a system call and page faults each time. Keep them
    // on the heap, where freed memory is reused, but give back more than
    // 16 MiB free at a heap's top: trimming at 128 MiB, a streamed `pardyn
    // inverse` peaked about 15 MB higher at 10^7 and 10^8 rows, and was no
    // faster.
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: called before any thread exists or any allocation is large;
    // both are documented mallopt parameters.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 16 << 20);
    }
    match cli::run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(cli::EXIT_ERROR)
        }
    }
}
