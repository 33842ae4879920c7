//! `skycell trace`: the users' paths of any config as a trace CSV, so a
//! generated trace and a recorded one are interchangeable; with
//! `--from-sumo`, vehicles of a SUMO simulation.

use anyhow::anyhow;
use skycell::mobility::{Area, FlightOf, UserPaths, sumo::Fcd, trace};

use crate::cli::TraceArgs;
use crate::output::write_atomic_with;
use crate::setup::load_scenario;
use crate::{Failure, input};

pub fn trace(a: TraceArgs) -> Result<(), Failure> {
    let (_, sc, _) = load_scenario(&a.config, &[])?;
    if let Some(file) = &a.from_sumo {
        return from_sumo(&a, file, &sc);
    }
    let mut paths = UserPaths::new(sc.users().len(), sc.steps());
    write_atomic_with(&a.out, |w| {
        let mut tw = trace::TraceWriter::new(w)?;
        for f in 0..a.flights {
            sc.motion().fill(FlightOf::Eval(f), sc.users(), &mut paths);
            tw.flight(f as usize, &paths, sc.step_s())?;
        }
        tw.finish()
    })?;
    Ok(())
}

/// The vehicles of a SUMO floating-car file as `a.flights` flights of the
/// config's steps (nothing written when the file or the request is refused).
fn from_sumo(a: &TraceArgs, file: &std::path::Path, sc: &skycell::scenario::Scenario) -> Result<(), Failure> {
    let offset: Vec<f64> = a
        .sumo_offset
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| input(anyhow!("--sumo-offset {:?}: expected \"x,y\" in metres", a.sumo_offset)))?;
    let [ox, oy] = offset[..] else {
        return Err(input(anyhow!("--sumo-offset {:?}: expected \"x,y\" in metres", a.sumo_offset)));
    };
    let text = std::fs::read_to_string(file).map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
    let fcd =
        Fcd::parse(&text, &Area::of(sc.config()), [ox, oy]).map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
    let users = a.users.map_or(sc.users().len(), |k| k as usize);
    let flights = fcd
        .seat(users, a.flights as usize, sc.steps(), sc.step_s(), a.sumo_begin)
        .map_err(|e| input(anyhow!("{}: {e}", file.display())))?;
    write_atomic_with(&a.out, |w| trace::write(w, sc.step_s(), &flights))?;
    Ok(())
}
