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
