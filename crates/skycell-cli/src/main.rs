//! `skycell`: train, evaluate and compare trajectories of aerial base
//! stations. A thin pipeline: flags -> config -> library -> writers.

mod cache;
mod cli;
mod commands;
mod output;
mod paper;
mod progress;
mod run;
mod setup;

use std::process::ExitCode;

use clap::Parser;

/// A failure, with the exit code it maps to.
#[derive(Debug)]
pub enum Failure {
    /// Bad input (config, flags, JSON): exit code 2, nothing written.
    Input(anyhow::Error),
    /// Anything else (I/O): exit code 1.
    Runtime(anyhow::Error),
    /// Stopped by SIGINT/SIGTERM after writing a checkpoint: exit code 130.
    Interrupted(anyhow::Error),
}

impl<E: Into<anyhow::Error>> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure::Runtime(e.into())
    }
}

/// Marks an error as bad input.
pub fn input<E: Into<anyhow::Error>>(e: E) -> Failure {
    Failure::Input(e.into())
}

fn main() -> ExitCode {
    #[cfg(feature = "deep")]
    if std::env::var_os("CANDLE_NUM_THREADS").is_none() {
        // The deep learners' networks run on one thread (candle's pool of
        // two spins against the environments, which step on rayon's):
        // set before any thread starts, so nothing reads the environment
        // meanwhile.
        // SAFETY: the process is single-threaded here.
        unsafe { std::env::set_var("CANDLE_NUM_THREADS", "1") };
    }
    #[cfg(all(feature = "deep", target_os = "linux", target_env = "gnu"))]
    {
        unsafe extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        // glibc maps every allocation of 128 KiB and more afresh and
        // unmaps it when freed: the networks' tensors, made and dropped at
        // every operation, page-fault all the time. Keep them in the heap.
        // SAFETY: glibc's mallopt, called before any allocation of size.
        unsafe {
            mallopt(-3, 1 << 30); // M_MMAP_THRESHOLD
            mallopt(-1, 1 << 30); // M_TRIM_THRESHOLD
        }
    }
    let args = cli::Cli::parse();
    match commands::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted(e)) => {
            eprintln!("{e:#}");
            ExitCode::from(130)
        }
    }
}
