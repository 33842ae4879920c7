//! Vehicles from SUMO (`sumo --fcd-output`, floating-car data) as users:
//! `skycell trace --from-sumo FILE.xml` writes them as a trace
//! ([`super::trace`]).
//!
//! **The file.** `<timestep time="T">` elements in increasing time, each
//! with `<vehicle id="V" x="X" y="Y" .../>` children (other attributes and
//! elements are ignored; persons and containers too). A vehicle's position
//! between two of its samples is linear in time; it is in the simulation
//! from its first sample to its last.
//!
//! **Onto the area.** SUMO's x, y are metres in the network's own plane;
//! a vehicle at (x, y) is at (x_min + x - ox, y_min + y - oy) of the area,
//! `offset` = (ox, oy) (0, 0 by default: a network generated over
//! [0, 3000] m fits the paper's area as it is). A sample outside the area
//! is refused (crop the network or choose the offset): users never leave
//! the area.
//!
//! **Vehicles to users.** A user is a seat that one vehicle holds at a
//! time. Flight f covers the times begin + f T dt ... begin + (f + 1) T dt
//! (`begin`: the first timestep by default); at its first step the K seats
//! go to the K vehicles present that entered the simulation first (ties:
//! the order of the file); at every later step, a seat whose vehicle has
//! left goes to the vehicle present and seatless that entered first. A
//! user's position is its vehicle's at each step time (the trace is linear
//! between steps, so a change of vehicle moves the user in a straight line
//! within one step). Too few vehicles at a step time, or a flight past the
//! last timestep, is refused.

use super::{Area, UserPaths};
use crate::error::SumoError;

/// One vehicle's samples, in time order.
#[derive(Debug, Clone)]
struct Track {
    samples: Vec<(f64, [f64; 2])>,
}

impl Track {
    fn first(&self) -> f64 {
        self.samples[0].0
    }

    fn last(&self) -> f64 {
        self.samples[self.samples.len() - 1].0
    }

    fn present(&self, time: f64) -> bool {
        self.first() <= time && time <= self.last()
    }

    /// The position at `time` (inside [first, last]), linear between
    /// samples as a trace's.
    fn at(&self, time: f64) -> [f64; 2] {
        super::trace::at(&self.samples, time)
    }
}

/// The vehicles of a floating-car file, mapped onto the area.
#[derive(Debug, Clone)]
pub struct Fcd {
    /// In order of first appearance.
    tracks: Vec<Track>,
    /// The first and last timestep, s.
    span: (f64, f64),
}

impl Fcd {
    /// Vehicles in the file.
    pub fn vehicles(&self) -> usize {
        self.tracks.len()
    }

    /// The first and the last timestep, seconds.
    pub fn span_s(&self) -> (f64, f64) {
        self.span
    }

    /// Reads floating-car XML (see the module docs), each vehicle's (x, y)
    /// moved by `-offset` onto `area`. The error names the line and the rule.
    pub fn parse(text: &str, area: &Area, offset: [f64; 2]) -> Result<Self, SumoError> {
        let doc = roxmltree::Document::parse(text).map_err(|e| whole(format!("not XML: {e}")))?;
        // Only on an error: finding a line scans the text from its start.
        let at_line =
            |n: roxmltree::Node, rule: String| SumoError { line: Some(doc.text_pos_at(n.range().start).row), rule };
        let mut index: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
        let mut tracks: Vec<Track> = Vec::new();
        let mut span: Option<(f64, f64)> = None;
        for step in doc.root_element().children().filter(|n| n.has_tag_name("timestep")) {
            let time = number(step, "time").map_err(|e| at_line(step, e))?;
            if let Some((_, prev)) = span
                && time <= prev
            {
                return Err(at_line(
                    step,
                    format!("timestep time = {time} is not after the previous one ({prev}); time must increase"),
                ));
            }
            span = Some((span.map_or(time, |s| s.0), time));
            for v in step.children().filter(|n| n.has_tag_name("vehicle")) {
                let at = |e: String| at_line(v, e);
                let id = v.attribute("id").ok_or_else(|| at("vehicle without the attribute `id`".into()))?;
                let (x, y) = (number(v, "x").map_err(at)?, number(v, "y").map_err(at)?);
                let p = [area.min[0] + x - offset[0], area.min[1] + y - offset[1]];
                if p[0] < area.min[0] || p[0] > area.max[0] || p[1] < area.min[1] || p[1] > area.max[1] {
                    return Err(at(format!(
                        "vehicle {id:?} at SUMO ({x}, {y}) is at ({}, {}), outside the area [{}, {}] x [{}, {}]; crop the network or set the offset",
                        p[0], p[1], area.min[0], area.max[0], area.min[1], area.max[1]
                    )));
                }
                let i = *index.entry(id).or_insert_with(|| {
                    tracks.push(Track { samples: Vec::new() });
                    tracks.len() - 1
                });
                if tracks[i].samples.last().is_some_and(|&(t, _)| t == time) {
                    return Err(at(format!("vehicle {id:?} twice in the timestep at {time} s")));
                }
                tracks[i].samples.push((time, p));
            }
        }
        let span = span.ok_or_else(|| whole("no <timestep> element: empty".into()))?;
        if tracks.is_empty() {
            return Err(whole("no <vehicle> in any timestep: empty".into()));
        }
        Ok(Self { tracks, span })
    }

    /// The paths of `flights` flights of `users` users over `steps` steps
    /// of `dt` seconds from `begin_s` (the first timestep when `None`),
    /// seated as the module docs say.
    pub fn seat(
        &self,
        users: usize,
        flights: usize,
        steps: usize,
        dt: f64,
        begin_s: Option<f64>,
    ) -> Result<Vec<UserPaths>, SumoError> {
        let begin = begin_s.unwrap_or(self.span.0);
        let need = begin + (flights * steps) as f64 * dt;
        if begin < self.span.0 || need > self.span.1 + 1e-9 {
            return Err(whole(format!(
                "{flights} flights of {steps} steps of {dt} s from {begin} s need the times {begin}..{need} s; the file covers {}..{} s",
                self.span.0, self.span.1
            )));
        }
        let mut out = Vec::with_capacity(flights);
        let mut seated = vec![false; self.tracks.len()];
        for f in 0..flights {
            let mut paths = UserPaths::new(users, steps);
            let mut seats: Vec<Option<usize>> = vec![None; users];
            seated.fill(false);
            for s in 0..=steps {
                let time = begin + (f * steps + s) as f64 * dt;
                self.fill_seats(&mut seats, &mut seated, time).map_err(|have| {
                    whole(format!(
                        "at {time} s (flight {f}, step {s}) only {have} vehicles are in the simulation for {users} users; ask for fewer users or a busier time"
                    ))
                })?;
                for (k, seat) in seats.iter().enumerate() {
                    paths.xy[s * users + k] = self.tracks[seat.expect("seated")].at(time);
                }
            }
            out.push(paths);
        }
        Ok(out)
    }

    /// Frees the seats whose vehicle has left by `time` and gives every free
    /// seat to the present seatless vehicle that entered first. `Err`: the
    /// vehicles present, too few.
    fn fill_seats(&self, seats: &mut [Option<usize>], seated: &mut [bool], time: f64) -> Result<(), usize> {
        for seat in seats.iter_mut() {
            if let Some(v) = *seat
                && !self.tracks[v].present(time)
            {
                seated[v] = false;
                *seat = None;
            }
        }
        let mut next = 0;
        for seat in seats.iter_mut().filter(|s| s.is_none()) {
            while next < self.tracks.len() && (seated[next] || !self.tracks[next].present(time)) {
                next += 1;
            }
            if next == self.tracks.len() {
                return Err(self.tracks.iter().filter(|t| t.present(time)).count());
            }
            seated[next] = true;
            *seat = Some(next);
        }
        Ok(())
    }
}

/// An error of the whole file or request (no line to blame).
fn whole(rule: String) -> SumoError {
    SumoError { line: None, rule }
}

/// The finite number in attribute `name` of `node`.
fn number(node: roxmltree::Node, name: &str) -> Result<f64, String> {
    let tag = node.tag_name().name();
    let raw = node.attribute(name).ok_or_else(|| format!("<{tag}> without the attribute `{name}`"))?;
    match raw.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("<{tag}> {name} = {raw:?} is not a finite number")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const AREA: Area = Area { min: [0.0, 0.0], max: [3000.0, 3000.0] };

    fn fcd(body: &str) -> String {
        format!("<?xml version=\"1.0\"?>\n<fcd-export>\n{body}</fcd-export>\n")
    }

    fn step(t: f64, vehicles: &[(&str, f64, f64)]) -> String {
        let mut s = format!("  <timestep time=\"{t:.2}\">\n");
        for (id, x, y) in vehicles {
            s += &format!("    <vehicle id=\"{id}\" x=\"{x:.2}\" y=\"{y:.2}\" angle=\"0\" speed=\"1\"/>\n");
        }
        s + "  </timestep>\n"
    }

    #[test]
    fn vehicles_become_seated_users_and_a_leaving_one_hands_its_seat_on() {
        // a: 0-30 s moving east 10 m/s; b: 0-60 s still; c enters at 20 s.
        let mut body = String::new();
        for t in 0..=6 {
            let t = t as f64 * 10.0;
            let mut v = Vec::new();
            if t <= 30.0 {
                v.push(("a", 100.0 + t, 500.0));
            }
            v.push(("b", 800.0, 800.0));
            if t >= 20.0 {
                v.push(("c", 2000.0 - t, 1000.0));
            }
            body += &step(t, &v);
        }
        let f = Fcd::parse(&fcd(&body), &AREA, [0.0, 0.0]).unwrap();
        assert_eq!((f.vehicles(), f.span_s()), (3, (0.0, 60.0)));
        // Two users, two flights of 2 steps of 15 s: times 0, 15, 30 and 30, 45, 60.
        let p = f.seat(2, 2, 2, 15.0, None).unwrap();
        assert_eq!(p[0].at(0), [[100.0, 500.0], [800.0, 800.0]]);
        assert_eq!(p[0].at(1), [[115.0, 500.0], [800.0, 800.0]], "linear between samples");
        assert_eq!(p[0].at(2), [[130.0, 500.0], [800.0, 800.0]], "a's last sample");
        // Flight 1 seats afresh: a is still there at 30 s.
        assert_eq!(p[1].at(0), [[130.0, 500.0], [800.0, 800.0]]);
        // At 45 s a has left: its seat goes to c.
        assert_eq!(p[1].at(1), [[1955.0, 1000.0], [800.0, 800.0]]);
        // The offset moves every vehicle; beyond the file's end is refused.
        let g = Fcd::parse(&fcd(&body), &AREA, [50.0, -10.0]).unwrap();
        assert_eq!(g.seat(2, 1, 2, 15.0, None).unwrap()[0].at(0), [[50.0, 510.0], [750.0, 810.0]]);
        let e = f.seat(2, 3, 2, 15.0, None).unwrap_err();
        assert!(e.line.is_none() && e.rule.contains("file covers 0..60"), "{e}");
        let e = f.seat(3, 1, 2, 15.0, None).unwrap_err().to_string();
        assert!(e.contains("at 0 s (flight 0, step 0) only 2 vehicles"), "{e}");
        assert_eq!(f.seat(1, 1, 2, 15.0, Some(25.0)).unwrap()[0].at(0), [[125.0, 500.0]]);
    }

    #[test]
    fn malformed_files_are_refused_with_the_line_and_the_rule() {
        let ok = step(0.0, &[("a", 1.0, 1.0)]);
        let cases = [
            (step(10.0, &[("a", 1.0, 1.0)]) + &step(5.0, &[("a", 2.0, 1.0)]), "line 6: timestep time = 5 is not after"),
            (step(0.0, &[("a", 3500.0, 1.0)]), "line 4: vehicle \"a\" at SUMO (3500, 1) is at (3500, 1), outside"),
            (ok.replace(" x=\"1.00\"", ""), "line 4: <vehicle> without the attribute `x`"),
            (ok.replace("id=\"a\" ", ""), "line 4: vehicle without the attribute `id`"),
            (ok.replace("y=\"1.00\"", "y=\"north\""), "line 4: <vehicle> y = \"north\" is not a finite number"),
            (ok.replace(" time=\"0.00\"", ""), "line 3: <timestep> without the attribute `time`"),
            (String::new(), "no <timestep> element: empty"),
            (step(0.0, &[]), "no <vehicle> in any timestep: empty"),
            (ok.replace("</timestep>", "<vehicle id=\"a\" x=\"2\" y=\"2\"/></timestep>"), "twice in the timestep"),
        ];
        for (body, want) in cases {
            let e = Fcd::parse(&fcd(&body), &AREA, [0.0, 0.0]).unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} should say {want:?}");
        }
        let e = Fcd::parse("<fcd-export>", &AREA, [0.0, 0.0]).unwrap_err();
        assert!(e.line.is_none() && e.rule.starts_with("not XML"), "{e:?}");
    }
}
