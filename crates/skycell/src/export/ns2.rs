//! The ns-2 movement trace that ns-3's `Ns2MobilityHelper` reads: node j is
//! ABS j, placed at its start (`set X_`, `Y_`, `Z_`) and sent at each step
//! to its next place with the speed that reaches it one step later
//! (`setdest`); a change of height is set at the step it is reached (ns-2's
//! `setdest` moves in the plane). Local metres of the area, times in s.

use super::{Flight, Format, num};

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
                if b.h_m != a.h_m {
                    out.push_str(&format!("$ns_ at {} \"$node_({j}) set Z_ {}\"\n", num(b.t_s), num(b.h_m)));
                }
            }
        }
        out.into_bytes()
    }
}
