//! CSV: `flight,step,t_s,abs,x_m,y_m,h_m,lat_deg,lon_deg`, one row per step
//! and ABS.

use serde::Serialize;

use super::{Flight, Format};
use crate::report::csv::{records, shortest};

/// One ABS at one step.
#[derive(Serialize)]
struct Row {
    flight: usize,
    step: usize,
    #[serde(serialize_with = "shortest")]
    t_s: f64,
    abs: usize,
    #[serde(serialize_with = "shortest")]
    x_m: f64,
    #[serde(serialize_with = "shortest")]
    y_m: f64,
    #[serde(serialize_with = "shortest")]
    h_m: f64,
    #[serde(serialize_with = "shortest")]
    lat_deg: f64,
    #[serde(serialize_with = "shortest")]
    lon_deg: f64,
}

/// Local and geographic places, step by step.
pub struct Csv;

impl Format for Csv {
    fn name(&self) -> &'static str {
        "csv"
    }
    fn about(&self) -> &'static str {
        "CSV: flight, step, t_s, abs, x_m, y_m, h_m, lat_deg, lon_deg (every ABS)"
    }
    fn extension(&self) -> &'static str {
        "csv"
    }
    fn write(&self, flight: &Flight, _abs: usize) -> Vec<u8> {
        records(flight.tracks.iter().flat_map(|t| {
            t.points.iter().map(move |p| Row {
                flight: flight.flight,
                step: p.step,
                t_s: p.t_s,
                abs: t.abs,
                x_m: p.x_m,
                y_m: p.y_m,
                h_m: p.h_m,
                lat_deg: p.lat_deg,
                lon_deg: p.lon_deg,
            })
        }))
    }
}
