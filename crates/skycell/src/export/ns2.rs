//! The ns-2 movement trace that ns-3's `Ns2MobilityHelper` reads: node j is
//! ABS j, placed at its start (`set X_`, `Y_`, `Z_`) and sent at each step
//! to its next place with the speed that reaches it one step later
//! (`setdest`). Local metres of the area, times in s. ns-2's `setdest`
//! moves in the plane, and ns-3's helper (3.37) moves a node back to its
//! first place on a timed `set Z_`: a flight that changes height is
//! refused (its CSV or KML keeps the heights).

use super::{Flight, Format, FormatError, num};

/// ns-2 movement trace.
pub struct Ns2;

impl Format for Ns2 {
    fn name(&self) -> &'static str {
        "ns2"
    }
    fn about(&self) -> &'static str {
        "ns-2 movement trace (every ABS; ns-3's Ns2MobilityHelper reads it)"
    }
    fn extension(&self) -> &'static str {
        "ns_movements"
    }
    fn check(&self, flight: &Flight) -> Result<(), FormatError> {
        for t in &flight.tracks {
            if let Some(p) = t.points.iter().find(|p| p.h_m != t.points[0].h_m) {
                return Err(FormatError::ChangesHeight {
                    format: "an ns-2 trace",
                    abs: t.abs,
                    step: p.step,
                    from_m: t.points[0].h_m,
                    to_m: p.h_m,
                });
            }
        }
        Ok(())
    }
    fn write(&self, flight: &Flight, _abs: usize) -> Vec<u8> {
        let mut out = String::new();
        for t in &flight.tracks {
            let (j, p0) = (t.abs, t.points[0]);
            out.push_str(&format!(
                "$node_({j}) set X_ {}\n$node_({j}) set Y_ {}\n$node_({j}) set Z_ {}\n",
                num(p0.x_m),
                num(p0.y_m),
                num(p0.h_m)
            ));
        }
        for t in &flight.tracks {
            let j = t.abs;
            for w in t.points.windows(2) {
                let (a, b) = (w[0], w[1]);
                let d = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
                if d > 0.0 {
                    let speed = d / (b.t_s - a.t_s);
                    out.push_str(&format!(
                        "$ns_ at {} \"$node_({j}) setdest {} {} {}\"\n",
                        num(a.t_s),
                        num(b.x_m),
                        num(b.y_m),
                        num(speed)
                    ));
                }
            }
        }
        out.into_bytes()
    }
}
