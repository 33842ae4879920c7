//! KML: one `gx:Track` per ABS, a clock time (`<when>`, from the take-off
//! time) and a place (`<gx:coord>` longitude, latitude, height above the
//! ground) per step, what Google Earth and GIS tools read.

use super::{Flight, Format, iso8601, num};

/// KML 2.2 with Google's `gx:Track`.
pub struct Kml;

impl Format for Kml {
    fn name(&self) -> &'static str {
        "kml"
    }
    fn about(&self) -> &'static str {
        "KML: one track per ABS with a time per step (Google Earth, GIS tools)"
    }
    fn extension(&self) -> &'static str {
        "kml"
    }
    fn write(&self, flight: &Flight, _abs: usize) -> Vec<u8> {
        let mut out = String::from(
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
             <kml xmlns=\"http://www.opengis.net/kml/2.2\" xmlns:gx=\"http://www.google.com/kml/ext/2.2\">\n<Document>\n",
        );
        out.push_str(&format!(
            "<name>skycell: {}, flight {}</name>\n<description>steps of {} s; heights above the take-off ground, m</description>\n",
            escape(&flight.method),
            flight.flight,
            num(flight.step_s)
        ));
        for t in &flight.tracks {
            out.push_str(&format!(
                "<Placemark>\n<name>ABS {}</name>\n<gx:Track>\n<altitudeMode>relativeToGround</altitudeMode>\n",
                t.abs
            ));
            for p in &t.points {
                out.push_str(&format!("<when>{}</when>\n", iso8601(flight.takeoff_unix_s as f64 + p.t_s)));
            }
            for p in &t.points {
                out.push_str(&format!("<gx:coord>{} {} {}</gx:coord>\n", num(p.lon_deg), num(p.lat_deg), num(p.h_m)));
            }
            out.push_str("</gx:Track>\n</Placemark>\n");
        }
        out.push_str("</Document>\n</kml>\n");
        out.into_bytes()
    }
}

/// `s` with XML's five special characters escaped.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}
