//! `skycell trace`: the users' paths of any config as a trace CSV, so a
//! generated trace and a recorded one are interchangeable.

use skycell::mobility::{FlightOf, UserPaths, trace};

use crate::cli::TraceArgs;
use crate::output::write_atomic_with;
use crate::setup::load;
use crate::{Failure, input};

pub fn trace(a: TraceArgs) -> Result<(), Failure> {
    let (cfg, _) = load(&a.config, &[])?;
    let sc = cfg.validate().map_err(input)?;
    let mut paths = UserPaths::new(sc.users.len(), sc.steps);
    write_atomic_with(&a.out, |w| {
        let mut tw = trace::TraceWriter::new(w)?;
        for f in 0..a.flights {
            sc.motion.fill(FlightOf::Eval(f), &sc.users, &mut paths);
            tw.flight(f as usize, &paths, sc.step_s)?;
        }
        tw.finish()
    })?;
    Ok(())
}
