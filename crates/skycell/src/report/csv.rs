//! CSV bytes from flat `Serialize` records, with the `csv` crate.
//!
//! Floating-point fields carry `#[serde(serialize_with = "shortest")]`: they
//! are written as Rust's `Display` writes an `f64`, the shortest decimal that
//! reads back to the same bits (`1`, `0.1`, `31044.449187574068`), so a file
//! is byte-identical wherever and whenever it is written.

use serde::{Serialize, Serializer};

/// Writes an `f64` field as its shortest round-trip decimal.
pub fn shortest<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// Writes an `Option<f64>` field as its shortest decimal, or empty.
pub fn shortest_opt<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(x) => s.collect_str(x),
        None => s.serialize_none(),
    }
}

/// A CSV document: the header from the record's field names, one row per
/// record.
pub fn records<T: Serialize>(rows: impl IntoIterator<Item = T>) -> Vec<u8> {
    let mut w = ::csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).expect("a flat record serialises to memory");
    }
    w.into_inner().expect("flush to memory")
}

/// A reader of `bytes` whose header has every column of `columns`, or
/// why not: the reader's error, or "has no column a, b (it has: ...)".
pub fn reader_with<'a>(bytes: &'a [u8], columns: &[&str]) -> Result<::csv::Reader<&'a [u8]>, String> {
    let mut r = ::csv::Reader::from_reader(bytes);
    let header = r.headers().map_err(|e| e.to_string())?;
    let missing: Vec<&str> = columns.iter().copied().filter(|c| !header.iter().any(|h| h == *c)).collect();
    if !missing.is_empty() {
        let has = header.iter().collect::<Vec<_>>().join(", ");
        return Err(format!("has no column {} (it has: {has})", missing.join(", ")));
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Row {
        name: &'static str,
        #[serde(serialize_with = "shortest")]
        x: f64,
        #[serde(serialize_with = "shortest_opt")]
        gap: Option<f64>,
    }

    #[test]
    fn floats_are_written_as_display_writes_them() {
        let bytes =
            records([Row { name: "a", x: 1.0, gap: None }, Row { name: "b, c", x: 0.1 + 0.2, gap: Some(1e-7) }]);
        assert_eq!(String::from_utf8(bytes).unwrap(), "name,x,gap\na,1,\n\"b, c\",0.30000000000000004,0.0000001\n");
    }
}
