//! One module per subcommand; each reads top to bottom as a pipeline:
//! config -> scenario -> library -> writers.

mod aggregate;
mod alloc;
mod bench;
mod channel;
mod compare;
mod docs;
mod eval;
mod export;
mod replay;
mod score;
mod study;
mod suite;
mod sweep;
mod trace;
mod train;

use skycell::config::Config;

use crate::Failure;
use crate::cli::{Cli, Command};

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::Train(a) => train::train(a),
        Command::Config => {
            print!("{}", Config::default().to_annotated_toml());
            Ok(())
        }
        Command::Channel(a) => channel::channel(a),
        Command::Alloc => alloc::alloc(),
        Command::Bench(a) => bench::bench(a),
        Command::Eval(a) => eval::eval(a),
        Command::Compare(a) => compare::compare(a),
        Command::Study(a) => study::study(a),
        Command::Sweep(a) => sweep::sweep(a),
        Command::Aggregate(a) => aggregate::aggregate(a),
        Command::Replay(a) => replay::replay(a),
        Command::Trace(a) => trace::trace(a),
        Command::Score(a) => score::score(a),
        Command::Export(a) => export::export(a),
        Command::Docs(a) => docs::docs(a),
    }
}
