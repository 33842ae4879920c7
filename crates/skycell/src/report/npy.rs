//! NumPy's `.npy` format (version 1.0) for float64 arrays: what
//! `numpy.load` reads with nothing else. Little-endian `<f8`, C order.

use std::io::{self, Write};

const MAGIC: &[u8] = b"\x93NUMPY\x01\x00";

/// The header of a C-order `<f8` array of `shape`, padded so the data starts
/// at a multiple of 64 bytes.
fn header(shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape_text}, }}");
    let unpadded = MAGIC.len() + 2 + dict.len() + 1;
    dict.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    dict.push('\n');
    let mut h = MAGIC.to_vec();
    h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h
}

/// Writes an array of `shape` whose values, in C order, are the
/// concatenation of `rows`.
pub fn write_f64<'a>(mut w: impl Write, shape: &[usize], rows: impl Iterator<Item = &'a [f64]>) -> io::Result<()> {
    w.write_all(&header(shape))?;
    let mut n = 0usize;
    let mut buf = Vec::with_capacity(8 * 4096);
    for row in rows {
        for chunk in row.chunks(4096) {
            buf.clear();
            for v in chunk {
                buf.extend_from_slice(&v.to_le_bytes());
            }
            w.write_all(&buf)?;
        }
        n += row.len();
    }
    if n != shape.iter().product::<usize>() {
        return Err(io::Error::other(format!("{n} values for the shape {shape:?}")));
    }
    Ok(())
}

/// A `.npy` file that cannot be read as the array asked for.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{rule}")]
pub struct NpyError {
    /// What is wrong.
    pub rule: String,
}

impl<S: Into<String>> From<S> for NpyError {
    fn from(rule: S) -> Self {
        NpyError { rule: rule.into() }
    }
}

/// Reads a C-order `<f8` array: its shape and values.
pub fn read_f64(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f64>), NpyError> {
    read_as_f64(bytes, &["<f8"])
}

/// Reads a C-order array of float64, int64 or int32 (little-endian), its
/// values as `f64`: its shape and values.
pub fn read_numbers(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f64>), NpyError> {
    read_as_f64(bytes, &["<f8", "<i8", "<i4"])
}

/// Reads a C-order array of one of the `dtypes` (`<f8`, `<i8`, `<i4`).
fn read_as_f64(bytes: &[u8], dtypes: &[&str]) -> Result<(Vec<usize>, Vec<f64>), NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a .npy file".into());
    }
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(NpyError::from(format!(".npy version {v} is not supported"))),
    };
    let dict = bytes.get(start..start + len).ok_or("truncated .npy header")?;
    let dict = std::str::from_utf8(dict).map_err(|_| "a .npy header that is not text")?;
    let dtype = dtypes.iter().copied().find(|d| dict.contains(&format!("'descr': '{d}'")));
    let Some(dtype) = dtype.filter(|_| dict.contains("'fortran_order': False")) else {
        return Err(NpyError::from(format!(
            "a .npy array of another type or order ({}); need little-endian {}, C order",
            dict.trim(),
            dtypes.join(" or ")
        )));
    };
    let width = if dtype == "<i4" { 4 } else { 8 };
    let shape_text = dict
        .split("'shape':")
        .nth(1)
        .and_then(|s| s.split(')').next())
        .map(|s| s.trim().trim_start_matches('('))
        .ok_or("no shape in the .npy header")?;
    let shape = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| format!("bad .npy shape ({shape_text})")))
        .collect::<Result<Vec<_>, _>>()?;
    let data = &bytes[start + len..];
    let n: usize = shape.iter().product();
    if data.len() != n * width {
        return Err(NpyError::from(format!(
            "the .npy data holds {} bytes for the shape {shape:?} ({} expected)",
            data.len(),
            n * width
        )));
    }
    let values = data
        .chunks_exact(width)
        .map(|c| match dtype {
            "<f8" => f64::from_le_bytes(c.try_into().expect("8 bytes")),
            "<i8" => i64::from_le_bytes(c.try_into().expect("8 bytes")) as f64,
            _ => i32::from_le_bytes(c.try_into().expect("4 bytes")) as f64,
        })
        .collect();
    Ok((shape, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_an_aligned_header() {
        let a = [1.5, -2.0, 0.1 + 0.2];
        let b = [f64::MAX, 0.0, -0.0];
        let mut out = Vec::new();
        write_f64(&mut out, &[2, 3], [&a[..], &b[..]].into_iter()).unwrap();
        let hlen = u16::from_le_bytes([out[8], out[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        assert!(
            std::str::from_utf8(&out[10..10 + hlen])
                .unwrap()
                .starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }")
        );
        let (shape, v) = read_f64(&out).unwrap();
        assert_eq!(shape, vec![2, 3]);
        assert_eq!(
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            a.iter().chain(&b).map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert!(write_f64(Vec::new(), &[2, 2], [&a[..]].into_iter()).is_err());
        assert!(read_f64(&out[..out.len() - 1]).is_err());
        assert!(read_f64(b"not numpy").is_err());
    }
}
