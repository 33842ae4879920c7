//! One ABS's flight as a MAVLink mission: QGroundControl's `.plan` (JSON)
//! and the plain-text `QGC WPL 110` file that MAVLink tools read.
//!
//! The items, in order: take-off to the flight's first height at its start
//! (`MAV_CMD_NAV_TAKEOFF`; the climb comes before t = 0), the ground speed
//! of the model (`MAV_CMD_DO_CHANGE_SPEED`: one cell per step), then one
//! `MAV_CMD_NAV_WAYPOINT` per step, except that a hover or a circling
//! stretch ([`super::legs`]) is one `MAV_CMD_NAV_LOITER_TIME` of its
//! duration at its centre (a multicopter hovers there; a fixed-wing circles
//! with the radius, which passes through both places of a circling), and
//! last `MAV_CMD_NAV_LAND` where the flight ends. Heights are relative to
//! the take-off place (`MAV_FRAME_GLOBAL_RELATIVE_ALT`).

use serde_json::{Value, json};

use super::{Flight, Format, Leg, Track, legs, num};

/// `MAV_CMD_NAV_WAYPOINT`.
pub const WAYPOINT: u16 = 16;
/// `MAV_CMD_NAV_LOITER_TIME`.
pub const LOITER_TIME: u16 = 19;
/// `MAV_CMD_NAV_LAND`.
pub const LAND: u16 = 21;
/// `MAV_CMD_NAV_TAKEOFF`.
pub const TAKEOFF: u16 = 22;
/// `MAV_CMD_DO_CHANGE_SPEED`.
pub const CHANGE_SPEED: u16 = 178;
/// `MAV_FRAME_GLOBAL`: the home line of a WPL file.
const FRAME_GLOBAL: u8 = 0;
/// `MAV_FRAME_MISSION`: a command without a place.
const FRAME_MISSION: u8 = 2;
/// `MAV_FRAME_GLOBAL_RELATIVE_ALT`.
const FRAME_RELATIVE: u8 = 3;

/// One mission item: command, frame and its seven parameters (NaN where
/// the parameter is left to the autopilot).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Item {
    /// The `MAV_CMD`.
    pub command: u16,
    /// The `MAV_FRAME`.
    pub frame: u8,
    /// param1 .. param4, latitude, longitude, altitude.
    pub params: [f64; 7],
}

/// The mission of one ABS.
pub fn items(flight: &Flight, track: &Track) -> Vec<Item> {
    let p = &track.points;
    let at = |command, q: [f64; 4], lat: f64, lon: f64, h: f64| Item {
        command,
        frame: FRAME_RELATIVE,
        params: [q[0], q[1], q[2], q[3], lat, lon, h],
    };
    let first = p[0];
    let mut out = vec![
        at(TAKEOFF, [0.0, 0.0, 0.0, f64::NAN], first.lat_deg, first.lon_deg, first.h_m),
        Item { command: CHANGE_SPEED, frame: FRAME_MISSION, params: [1.0, flight.speed_mps, -1.0, 0.0, 0.0, 0.0, 0.0] },
    ];
    for leg in legs(p) {
        match leg {
            Leg::Waypoint(i) => out.push(at(WAYPOINT, [0.0, 0.0, 0.0, f64::NAN], p[i].lat_deg, p[i].lon_deg, p[i].h_m)),
            Leg::Loiter { first, last, centre, radius_m } => {
                let (lat, lon) = flight.geo.to_geo(centre[0], centre[1]);
                let seconds = p[last].t_s - p[first].t_s;
                out.push(at(LOITER_TIME, [seconds, 0.0, radius_m, 0.0], lat, lon, p[first].h_m));
            }
        }
    }
    let end = p[p.len() - 1];
    out.push(at(LAND, [0.0, 0.0, 0.0, f64::NAN], end.lat_deg, end.lon_deg, 0.0));
    out
}

/// QGroundControl's plan file.
pub struct QgcPlan;

impl Format for QgcPlan {
    fn name(&self) -> &'static str {
        "qgc-plan"
    }
    fn about(&self) -> &'static str {
        "QGroundControl's .plan (JSON mission of one ABS: take-off, waypoints, loiters, land)"
    }
    fn extension(&self) -> &'static str {
        "plan"
    }
    fn per_abs(&self) -> bool {
        true
    }
    fn write(&self, flight: &Flight, abs: usize) -> Vec<u8> {
        let track = &flight.tracks[abs];
        let home = track.points[0];
        let items: Vec<Value> = items(flight, track)
            .iter()
            .enumerate()
            .map(|(i, it)| {
                let params: Vec<Value> =
                    it.params.iter().map(|&x| if x.is_nan() { Value::Null } else { json!(x) }).collect();
                let mut v = json!({
                    "autoContinue": true,
                    "command": it.command,
                    "doJumpId": i + 1,
                    "frame": it.frame,
                    "params": params,
                    "type": "SimpleItem",
                });
                if it.frame == FRAME_RELATIVE {
                    v["AMSLAltAboveTerrain"] = Value::Null;
                    v["Altitude"] = json!(it.params[6]);
                    v["AltitudeMode"] = json!(1);
                }
                v
            })
            .collect();
        let plan = json!({
            "fileType": "Plan",
            "version": 1,
            "groundStation": "QGroundControl",
            "geoFence": { "circles": [], "polygons": [], "version": 2 },
            "rallyPoints": { "points": [], "version": 2 },
            "mission": {
                "version": 2,
                "firmwareType": 12,
                "vehicleType": 2,
                "globalPlanAltitudeMode": 1,
                "cruiseSpeed": flight.speed_mps,
                "hoverSpeed": flight.speed_mps,
                "plannedHomePosition": [home.lat_deg, home.lon_deg, 0.0],
                "items": items,
            },
        });
        let mut bytes = serde_json::to_vec_pretty(&plan).expect("a plan serialises");
        bytes.push(b'\n');
        bytes
    }
}

/// The plain-text mission of MAVLink tools.
pub struct Wpl;

impl Format for Wpl {
    fn name(&self) -> &'static str {
        "wpl"
    }
    fn about(&self) -> &'static str {
        "QGC WPL 110 waypoint file (one ABS; what MAVLink tools and pymavlink read)"
    }
    fn extension(&self) -> &'static str {
        "waypoints"
    }
    fn per_abs(&self) -> bool {
        true
    }
    fn write(&self, flight: &Flight, abs: usize) -> Vec<u8> {
        let track = &flight.tracks[abs];
        let home = track.points[0];
        let mut out = String::from("QGC WPL 110\n");
        let home_item = Item {
            command: WAYPOINT,
            frame: FRAME_GLOBAL,
            params: [0.0, 0.0, 0.0, 0.0, home.lat_deg, home.lon_deg, 0.0],
        };
        for (i, it) in std::iter::once(home_item).chain(items(flight, track)).enumerate() {
            let p: Vec<String> = it.params.iter().map(|&x| if x.is_nan() { "nan".into() } else { num(x) }).collect();
            out.push_str(&format!("{i}\t{}\t{}\t{}\t{}\t1\n", u8::from(i == 0), it.frame, it.command, p.join("\t")));
        }
        out.into_bytes()
    }
}
