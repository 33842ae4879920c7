//! GeoJSON (RFC 7946): one `LineString` feature per ABS, positions as
//! [longitude, latitude, height above the take-off ground], and the time of
//! each position, s from the start, in the feature's `times_s`.

use serde_json::json;

use super::{Flight, Format, Leg, legs};

/// A GeoJSON feature collection.
pub struct GeoJson;

impl Format for GeoJson {
    fn name(&self) -> &'static str {
        "geojson"
    }
    fn about(&self) -> &'static str {
        "GeoJSON: one LineString per ABS, its times as properties (web maps, GIS tools)"
    }
    fn extension(&self) -> &'static str {
        "geojson"
    }
    fn write(&self, flight: &Flight, _abs: usize) -> Vec<u8> {
        let features: Vec<serde_json::Value> = flight
            .tracks
            .iter()
            .map(|t| {
                let coords: Vec<[f64; 3]> = t.points.iter().map(|p| [p.lon_deg, p.lat_deg, p.h_m]).collect();
                let times: Vec<f64> = t.points.iter().map(|p| p.t_s).collect();
                let loiters: Vec<serde_json::Value> = legs(&t.points)
                    .into_iter()
                    .filter_map(|l| match l {
                        Leg::Loiter { first, last, centre, radius_m } => {
                            let (lat, lon) = flight.geo.to_geo(centre[0], centre[1]);
                            Some(json!({
                                "from_s": t.points[first].t_s,
                                "to_s": t.points[last].t_s,
                                "lon_deg": lon,
                                "lat_deg": lat,
                                "radius_m": radius_m,
                            }))
                        }
                        Leg::Waypoint(_) => None,
                    })
                    .collect();
                json!({
                    "type": "Feature",
                    "geometry": { "type": "LineString", "coordinates": coords },
                    "properties": {
                        "abs": t.abs,
                        "method": flight.method,
                        "flight": flight.flight,
                        "step_s": flight.step_s,
                        "times_s": times,
                        "landed": t.landed,
                        "loiters": loiters,
                    },
                })
            })
            .collect();
        let doc = json!({ "type": "FeatureCollection", "features": features });
        let mut bytes = serde_json::to_vec(&doc).expect("GeoJSON serialises");
        bytes.push(b'\n');
        bytes
    }
}
