//! The `capabilities` block of a page: a table of what skycell does beyond
//! the paper, one row each with a number read from a committed artefact and
//! the guide that tells more.
//!
//! The block's artefact is a TOML file of rows:
//!
//! ```toml
//! [[row]]
//! what = "3GPP TR 36.777 aerial channels"
//! artefact = "docs/compare-3gpp-uma/compare.json"
//! at = "methods/name=qlearning/gap_to_optimum_pct"
//! number = "recommended learner {} below the proven optimum (UMa-AV)"
//! decimals = 2        # digits after the point (default 0)
//! scale = 1.0         # the number shown is offset + scale x the value
//! offset = 0.0
//! thousands = false   # a thousands separator (integers)
//! link = "docs/channels.md"
//! ```
//!
//! `at` walks the artefact's JSON: a key of an object, an index of an
//! array, or `key=value,key2=value2` for the element of an array whose
//! fields have those values. An artefact that records the version of
//! skycell that wrote it must record this one.

use serde::Deserialize;

use super::docs::{ArtefactError, Read, fresh};

/// The rows of the block.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Rows {
    row: Vec<Row>,
}

/// One capability.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Row {
    what: String,
    artefact: String,
    at: String,
    number: String,
    #[serde(default)]
    decimals: usize,
    #[serde(default = "one")]
    scale: f64,
    #[serde(default)]
    offset: f64,
    #[serde(default)]
    thousands: bool,
    link: String,
}

fn one() -> f64 {
    1.0
}

/// The table of the rows in `spec`; `read(path)` gives an artefact's text.
pub fn table(spec: &str, read: &Read<'_>) -> Result<String, ArtefactError> {
    let rows: Rows = toml::from_str(spec)
        .map_err(|e| ArtefactError::Parse { format: "table of rows", why: e.message().trim().to_string() })?;
    let mut out = String::from("| beyond the paper | measured | guide |\n|---|---|---|\n");
    for (i, r) in rows.row.iter().enumerate() {
        let cell = number(r, read).map_err(|e| e.at(format!("row {} (`{}`)", i + 1, r.what)))?;
        let name = r.link.rsplit('/').next().unwrap_or(&r.link);
        out.push_str(&format!("| {} | {cell} | [{name}]({}) |\n", r.what, r.link));
    }
    Ok(out)
}

/// The row's number in its words.
fn number(r: &Row, read: &Read<'_>) -> Result<String, ArtefactError> {
    let in_artefact = |e: ArtefactError| e.at(format!("`{}`", r.artefact));
    let text = read(&r.artefact).map_err(in_artefact)?;
    let json: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| in_artefact(ArtefactError::Parse { format: "JSON", why: e.to_string() }))?;
    if let Some(v) = json.get("version").and_then(|v| v.as_str()) {
        fresh(v).map_err(in_artefact)?;
    }
    let value = walk(&json, &r.at)?.as_f64().ok_or_else(|| ArtefactError::NotNumber(r.at.clone()))?;
    let x = r.offset + r.scale * value;
    let shown = if r.thousands { thousands(x) } else { format!("{x:.*}", r.decimals) };
    if !r.number.contains("{}") {
        return Err(ArtefactError::NoPlaceholder);
    }
    Ok(r.number.replacen("{}", &shown, 1))
}

/// The value at `at` (see the module docs).
fn walk<'a>(json: &'a serde_json::Value, at: &str) -> Result<&'a serde_json::Value, ArtefactError> {
    let mut node = json;
    for seg in at.split('/') {
        node = match node {
            serde_json::Value::Array(items) if seg.contains('=') => items
                .iter()
                .find(|item| {
                    seg.split(',').all(|kv| {
                        let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
                        item.get(k).is_some_and(|x| {
                            x.as_str().map_or(x.as_f64().is_some() && x.as_f64() == v.parse().ok(), |s| s == v)
                        })
                    })
                })
                .ok_or_else(|| ArtefactError::Missing(format!("element `{seg}` in `{at}`")))?,
            serde_json::Value::Array(items) => seg
                .parse::<usize>()
                .ok()
                .and_then(|i| items.get(i))
                .ok_or_else(|| ArtefactError::Missing(format!("index `{seg}` in `{at}`")))?,
            _ => node.get(seg).ok_or_else(|| ArtefactError::Missing(format!("key `{seg}` in `{at}`")))?,
        };
    }
    Ok(node)
}

/// An integer with thousands separators: 571,929.
fn thousands(x: f64) -> String {
    let digits = format!("{:.0}", x.abs());
    let mut out = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i) % 3 == 0 {
            out.push(',');
        }
        out.push(c);
    }
    if x < 0.0 { format!("-{out}") } else { out }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_its_number_by_key_index_and_selector() {
        let art = format!(
            r#"{{"version": "{}", "methods": [{{"name": "a", "x": 1.5}}, {{"name": "b", "x": 2.25, "part": 3}}], "n": 1234567}}"#,
            crate::VERSION
        );
        let read =
            |p: &str| if p == "a.json" { Ok(art.clone()) } else { Err(ArtefactError::Read("no such file".into())) };
        let spec = r#"
[[row]]
what = "B"
artefact = "a.json"
at = "methods/name=b,part=3/x"
number = "{} per cent"
decimals = 1
scale = -10.0
offset = 100.0
link = "docs/b.md"

[[row]]
what = "N"
artefact = "a.json"
at = "n"
number = "{} steps/s"
thousands = true
link = "docs/n.md"

[[row]]
what = "I"
artefact = "a.json"
at = "methods/0/x"
number = "x = {}"
decimals = 2
link = "x.md"
"#;
        let t = table(spec, &read).unwrap();
        assert!(t.contains("| B | 77.5 per cent | [b.md](docs/b.md) |"), "{t}");
        assert!(t.contains("| N | 1,234,567 steps/s | [n.md](docs/n.md) |"), "{t}");
        assert!(t.contains("| I | x = 1.50 | [x.md](x.md) |"), "{t}");
        let bad = spec.replace("name=b,part=3", "name=c");
        let err = table(&bad, &read).unwrap_err();
        assert!(err.to_string().contains("row 1 (`B`): no element `name=c`"), "{err}");
        assert!(matches!(&err, ArtefactError::In { why, .. } if matches!(**why, ArtefactError::Missing(_))), "{err:?}");
        let stale = art.replace(crate::VERSION, "0.0.0-old");
        let read_stale = |_: &str| Ok(stale.clone());
        let err = table(spec, &read_stale).unwrap_err();
        assert!(
            err.to_string().contains("`a.json`: written by skycell 0.0.0-old")
                && err.to_string().contains("regenerate"),
            "{err}"
        );
        let no_value = spec.replace("{} steps/s", "steps/s");
        assert!(
            matches!(table(&no_value, &read), Err(ArtefactError::In { why, .. }) if *why == ArtefactError::NoPlaceholder)
        );
    }
}
