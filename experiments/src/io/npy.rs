//! NumPy `.npy` files in C order: written as little-endian `float32` or `float64`, read as `float32`.

use anyhow::{Context, Result, bail, ensure};
use std::path::Path;

const MAGIC: &[u8] = b"\x93NUMPY";

/// A value type `.npy` files are written in.
trait Element: Copy {
    /// The NumPy type string (`<f4`, `<f8`).
    const DESCR: &'static str;
    /// Appends the value's little-endian bytes.
    fn push_le(self, bytes: &mut Vec<u8>);
}

impl Element for f32 {
    const DESCR: &'static str = "<f4";
    fn push_le(self, bytes: &mut Vec<u8>) {
        bytes.extend_from_slice(&self.to_le_bytes());
    }
}

impl Element for f64 {
    const DESCR: &'static str = "<f8";
    fn push_le(self, bytes: &mut Vec<u8>) {
        bytes.extend_from_slice(&self.to_le_bytes());
    }
}

/// The bytes of a version-1.0 `.npy` file holding `data` with `shape` (C order, `<f4`).
pub fn to_bytes(shape: &[usize], data: &[f32]) -> Result<Vec<u8>> {
    encode(shape, data)
}

/// The bytes of a version-1.0 `.npy` file holding `data` with `shape` (C order, `<f8`): for
/// values that must reach the reader bit for bit.
pub fn to_bytes_f64(shape: &[usize], data: &[f64]) -> Result<Vec<u8>> {
    encode(shape, data)
}

/// The one encoder behind [`to_bytes`] and [`to_bytes_f64`]; typed entry points keep a float
/// literal from silently choosing the wider type.
fn encode<T: Element>(shape: &[usize], data: &[T]) -> Result<Vec<u8>> {
    let count: usize = shape.iter().product();
    ensure!(
        count == data.len(),
        "npy: shape {shape:?} holds {count} values, not {}",
        data.len()
    );
    let dims = match shape {
        [one] => format!("({one},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    let descr = T::DESCR;
    let mut header = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {dims}, }}");
    // Magic, version and length take 10 bytes; the header ends in '\n' and the data starts on
    // a 64-byte boundary.
    let unpadded = MAGIC.len() + 4 + header.len() + 1;
    header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
    header.push('\n');
    let header_len = u16::try_from(header.len()).context("npy: header too long")?;
    let mut bytes = Vec::with_capacity(MAGIC.len() + 4 + header.len() + size_of_val(data));
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&[1, 0]);
    bytes.extend_from_slice(&header_len.to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    for &v in data {
        v.push_le(&mut bytes);
    }
    Ok(bytes)
}

/// Writes `data` with `shape` to `path` as `.npy`, atomically.
pub fn write(path: &Path, shape: &[usize], data: &[f32]) -> Result<()> {
    crate::io::write_atomic(path, &to_bytes(shape, data)?)
}

/// Parses a `.npy` file of `<f4` values in C order into its shape and values.
pub fn from_bytes(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f32>)> {
    ensure!(bytes.starts_with(MAGIC), "not a .npy file (no magic)");
    let (header_len, start) = match bytes.get(6) {
        Some(1) if bytes.len() >= 10 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        Some(2 | 3) if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => bail!("unsupported .npy version"),
    };
    let header = bytes
        .get(start..start + header_len)
        .context("truncated .npy header")?;
    let header = std::str::from_utf8(header).context("npy header is not text")?;
    let value_of = |key: &str| -> Result<&str> {
        let at = header
            .find(&format!("'{key}'"))
            .with_context(|| format!("npy header has no '{key}'"))?;
        let rest = header[at + key.len() + 2..].trim_start();
        rest.strip_prefix(':')
            .map(str::trim_start)
            .with_context(|| format!("npy header: malformed '{key}'"))
    };
    ensure!(
        value_of("descr")?.starts_with("'<f4'"),
        "npy data is not little-endian float32"
    );
    ensure!(
        value_of("fortran_order")?.starts_with("False"),
        "npy data is in Fortran order"
    );
    let shape_text = value_of("shape")?;
    let close = shape_text
        .find(')')
        .context("npy header: malformed shape")?;
    let shape: Vec<usize> = shape_text[1..close]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().context("npy header: malformed shape"))
        .collect::<Result<_>>()?;
    let count: usize = shape.iter().product();
    let data = &bytes[start + header_len..];
    ensure!(
        data.len() == 4 * count,
        "npy data has {} bytes; shape {shape:?} needs {}",
        data.len(),
        4 * count
    );
    let values = data
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    Ok((shape, values))
}

/// Reads a `.npy` file of `<f4` values in C order.
pub fn read(path: &Path) -> Result<(Vec<usize>, Vec<f32>)> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    from_bytes(&bytes).with_context(|| format!("{}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_alignment() {
        for shape in [vec![3usize, 2, 4], vec![5], vec![]] {
            let n: usize = shape.iter().product();
            let data: Vec<f32> = (0..n).map(|i| i as f32 * 0.1 - 1.0).collect();
            let bytes = to_bytes(&shape, &data).unwrap();
            let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
            assert_eq!((10 + header_len) % 64, 0);
            assert_eq!(bytes[10 + header_len - 1], b'\n');
            assert_eq!(from_bytes(&bytes).unwrap(), (shape, data));
        }
        assert!(to_bytes(&[2, 2], &[1.0]).is_err());
        let wide = to_bytes_f64(&[2], &[1.0, -2.5]).unwrap();
        let header_len = usize::from(u16::from_le_bytes([wide[8], wide[9]]));
        assert!(
            std::str::from_utf8(&wide[10..10 + header_len])
                .unwrap()
                .contains("'<f8'")
        );
        assert_eq!(wide.len(), 10 + header_len + 16);
        assert_eq!(wide[10 + header_len..18 + header_len], 1.0f64.to_le_bytes());
        assert!(from_bytes(b"not numpy").is_err());
    }
}
