//! A small reader and writer of NumPy's `.npz` archives (uncompressed, as `np.savez` writes).
//!
//! An `.npz` is a zip archive of `.npy` files. We write the zip by hand, stored without
//! compression, because the `zip` crate's default features compile three C compression
//! libraries and demonstrations are a few megabytes. `np.load` reads these files; we read
//! ours and any `np.savez` output, and say so when an archive is compressed.

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// The element types we store.
#[derive(Clone, Debug, PartialEq)]
pub enum ArrayData {
    /// `<f4`
    F32(Vec<f32>),
    /// `<f8`
    F64(Vec<f64>),
    /// `<i8`
    I64(Vec<i64>),
    /// `|b1`
    Bool(Vec<bool>),
}

impl ArrayData {
    fn descr(&self) -> &'static str {
        match self {
            ArrayData::F32(_) => "<f4",
            ArrayData::F64(_) => "<f8",
            ArrayData::I64(_) => "<i8",
            ArrayData::Bool(_) => "|b1",
        }
    }

    fn len(&self) -> usize {
        match self {
            ArrayData::F32(v) => v.len(),
            ArrayData::F64(v) => v.len(),
            ArrayData::I64(v) => v.len(),
            ArrayData::Bool(v) => v.len(),
        }
    }

    /// NumPy's name of the element type, for error messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            ArrayData::F32(_) => "float32",
            ArrayData::F64(_) => "float64",
            ArrayData::I64(_) => "int64",
            ArrayData::Bool(_) => "bool",
        }
    }
}

/// A C-order array: its shape and its elements.
#[derive(Clone, Debug, PartialEq)]
pub struct Array {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// `shape.iter().product()` elements in C order.
    pub data: ArrayData,
}

/// Serialises named arrays into the bytes of an `.npz` archive.
///
/// # Panics
/// If an array's element count disagrees with its shape (a programming error).
pub fn write_npz(arrays: &[(&str, &Array)]) -> Vec<u8> {
    let members: Vec<(String, Vec<u8>)> = arrays
        .iter()
        .map(|(name, array)| {
            assert_eq!(
                array.shape.iter().product::<usize>(),
                array.data.len(),
                "npz: array `{name}` has a shape that does not match its data"
            );
            (format!("{name}.npy"), npy_bytes(array))
        })
        .collect();
    write_stored_zip(&members)
}

/// The bytes of a zip archive holding `members` (file name, contents) stored without
/// compression, as `np.savez` writes them: the container of [`write_npz`], public so that tests
/// can zip `.npy` members it never would (made with [`npy_file`]).
pub fn write_stored_zip(members: &[(String, Vec<u8>)]) -> Vec<u8> {
    let mut out = Vec::new();
    let mut central = Vec::new();
    for (file_name, body) in members {
        let crc = crc32(body);
        let offset = out.len() as u32;
        // Local file header (APPNOTE 4.3.7): version 2.0, no flags, stored, DOS date 1980-01-01.
        out.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        out.extend_from_slice(&20u16.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&0x21u16.to_le_bytes());
        out.extend_from_slice(&crc.to_le_bytes());
        out.extend_from_slice(&(body.len() as u32).to_le_bytes());
        out.extend_from_slice(&(body.len() as u32).to_le_bytes());
        out.extend_from_slice(&(file_name.len() as u16).to_le_bytes());
        out.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(file_name.as_bytes());
        out.extend_from_slice(body);
        // Central directory record (APPNOTE 4.3.12).
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes());
        central.extend_from_slice(&20u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0u16.to_le_bytes());
        central.extend_from_slice(&0x21u16.to_le_bytes());
        central.extend_from_slice(&crc.to_le_bytes());
        central.extend_from_slice(&(body.len() as u32).to_le_bytes());
        central.extend_from_slice(&(body.len() as u32).to_le_bytes());
        central.extend_from_slice(&(file_name.len() as u16).to_le_bytes());
        central.extend_from_slice(&[0u8; 12]); // extra, comment, disk, internal and external attrs
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(file_name.as_bytes());
    }
    let central_offset = out.len() as u32;
    out.extend_from_slice(&central);
    // End of central directory record (APPNOTE 4.3.16).
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&[0u8; 4]);
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&(members.len() as u16).to_le_bytes());
    out.extend_from_slice(&(central.len() as u32).to_le_bytes());
    out.extend_from_slice(&central_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out
}

/// Parses an `.npz` archive into its arrays by name. Errors are plain messages; the caller
/// adds the file name.
pub fn read_npz(bytes: &[u8]) -> Result<BTreeMap<String, Array>, String> {
    let eocd = (0..=bytes.len().saturating_sub(22))
        .rev()
        .find(|&i| bytes[i..].starts_with(&0x0605_4b50u32.to_le_bytes()))
        .ok_or("not a zip archive (no end-of-central-directory record); truncated?")?;
    let entries = u16_at(bytes, eocd + 10)? as usize;
    let mut at = u32_at(bytes, eocd + 16)? as usize;
    let mut arrays = BTreeMap::new();
    // Members occupy disjoint bytes; a directory that lists more than the archive holds (the
    // same member over and over) would otherwise cost a CRC pass over it per entry.
    let mut member_bytes = 0usize;
    for _ in 0..entries {
        if u32_at(bytes, at)? != 0x0201_4b50 {
            return Err("corrupt zip central directory".into());
        }
        let method = u16_at(bytes, at + 10)?;
        let crc = u32_at(bytes, at + 16)?;
        let size = u32_at(bytes, at + 20)? as usize;
        let name_len = u16_at(bytes, at + 28)? as usize;
        let extra_len = u16_at(bytes, at + 30)? as usize;
        let comment_len = u16_at(bytes, at + 32)? as usize;
        let local = u32_at(bytes, at + 42)? as usize;
        let name = std::str::from_utf8(slice(bytes, at + 46, name_len)?)
            .map_err(|_| "an archive member's name is not UTF-8")?
            .to_owned();
        at += 46 + name_len + extra_len + comment_len;
        let array_name = name.strip_suffix(".npy").unwrap_or(&name).to_owned();
        if method != 0 {
            return Err(format!(
                "member `{name}` is compressed (method {method}); save with np.savez, not np.savez_compressed"
            ));
        }
        let start =
            local + 30 + u16_at(bytes, local + 26)? as usize + u16_at(bytes, local + 28)? as usize;
        member_bytes += size;
        if member_bytes > bytes.len() {
            return Err(format!(
                "the central directory lists more bytes than the archive holds ({} entries): corrupt",
                entries
            ));
        }
        let body = slice(bytes, start, size)?;
        if crc32(body) != crc {
            return Err(format!(
                "member `{name}` fails its CRC check: the file is corrupt"
            ));
        }
        let array = parse_npy(body).map_err(|e| format!("member `{name}`: {e}"))?;
        arrays.insert(array_name, array);
    }
    Ok(arrays)
}

/// One `.npy` file of `array`, format version 1.0.
fn npy_bytes(array: &Array) -> Vec<u8> {
    let mut shape = String::new();
    for d in &array.shape {
        let _ = write!(shape, "{d}, ");
    }
    let shape = match array.shape.len() {
        1 => shape.trim_end().to_owned(),
        _ => shape.trim_end_matches([',', ' ']).to_owned(),
    };
    let header = format!(
        "{{'descr': '{}', 'fortran_order': False, 'shape': ({shape}), }}",
        array.data.descr()
    );
    let mut body = Vec::with_capacity(array.data.len() * 8);
    match &array.data {
        ArrayData::F32(v) => v
            .iter()
            .for_each(|x| body.extend_from_slice(&x.to_le_bytes())),
        ArrayData::F64(v) => v
            .iter()
            .for_each(|x| body.extend_from_slice(&x.to_le_bytes())),
        ArrayData::I64(v) => v
            .iter()
            .for_each(|x| body.extend_from_slice(&x.to_le_bytes())),
        ArrayData::Bool(v) => body.extend(v.iter().map(|&b| u8::from(b))),
    }
    npy_file(&header, &body)
}

/// One `.npy` file, format version 1.0: the header dictionary `header` padded with spaces and a
/// newline to a multiple of 64 bytes as NumPy pads it, then `body`. Public so that tests can
/// write headers [`write_npz`] never would.
pub fn npy_file(header: &str, body: &[u8]) -> Vec<u8> {
    let mut header = header.to_owned();
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + body.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(body);
    out
}

fn parse_npy(bytes: &[u8]) -> Result<Array, String> {
    if !bytes.starts_with(b"\x93NUMPY") {
        return Err("not an .npy file".into());
    }
    let (header_len, header_start) = match bytes.get(6) {
        Some(1) => (u16_at(bytes, 8)? as usize, 10),
        Some(2 | 3) => (u32_at(bytes, 8)? as usize, 12),
        _ => return Err("unsupported .npy format version".into()),
    };
    let header = std::str::from_utf8(slice(bytes, header_start, header_len)?)
        .map_err(|_| "the .npy header is not text")?;
    let field = |key: &str| -> Result<&str, String> {
        let at = header
            .find(&format!("'{key}'"))
            .ok_or(format!("the .npy header has no `{key}`"))?;
        Ok(header[at + key.len() + 2..].trim_start_matches([':', ' ']))
    };
    // The whole quoted type string: its first three characters alone would read `<f4junk`
    // (or `<f4` followed by anything) as float32.
    let descr_field = field("descr")?;
    let descr = descr_field
        .strip_prefix(['\'', '"'])
        .and_then(|rest| rest.split_once(['\'', '"']))
        .map(|(inside, _)| inside)
        .ok_or_else(|| {
            let start: String = descr_field.chars().take(24).collect();
            format!("malformed descr `{start}`: expected a quoted type such as '<f4'")
        })?;
    if field("fortran_order")?.starts_with("True") {
        return Err("Fortran-order arrays are not supported; save a C-order array".into());
    }
    let shape_field = field("shape")?;
    let shape_text = shape_field
        .strip_prefix('(')
        .and_then(|rest| rest.split_once(')'))
        .map(|(inside, _)| inside)
        .ok_or_else(|| {
            let start: String = shape_field.chars().take(24).collect();
            format!("malformed shape `{start}`: expected a tuple such as `(12, 3)`")
        })?;
    let shape = shape_text
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<usize>()
                .map_err(|_| format!("malformed shape `({shape_text})`"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    // A crafted shape's product may exceed any length; such an array cannot be in the file.
    let too_large = || format!("shape {shape:?} holds more elements than can be addressed");
    let count = shape
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .ok_or_else(too_large)?;
    let body = &bytes[header_start + header_len..];
    let need = |width: usize| -> Result<&[u8], String> {
        let len = count.checked_mul(width).ok_or_else(too_large)?;
        body.get(..len).ok_or(format!(
            "holds {} bytes of data but shape {shape:?} needs {len}: truncated",
            body.len(),
        ))
    };
    let data = match descr {
        "<f4" => ArrayData::F32(
            need(4)?
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        "<f8" => ArrayData::F64(
            need(8)?
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        "<i8" => ArrayData::I64(
            need(8)?
                .chunks_exact(8)
                .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
                .collect(),
        ),
        "|b1" => ArrayData::Bool(need(1)?.iter().map(|&b| b != 0).collect()),
        other => {
            return Err(format!(
                "unsupported element type `{other}` (use float32, float64, int64 or bool)"
            ));
        }
    };
    Ok(Array { shape, data })
}

fn slice(bytes: &[u8], at: usize, len: usize) -> Result<&[u8], String> {
    bytes
        .get(at..at + len)
        .ok_or_else(|| "the archive ends early: truncated".to_owned())
}

fn u16_at(bytes: &[u8], at: usize) -> Result<u16, String> {
    Ok(u16::from_le_bytes(slice(bytes, at, 2)?.try_into().unwrap()))
}

fn u32_at(bytes: &[u8], at: usize) -> Result<u32, String> {
    Ok(u32::from_le_bytes(slice(bytes, at, 4)?.try_into().unwrap()))
}

/// CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), as zip uses.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0xEDB8_8320 & (crc & 1).wrapping_neg());
        }
    }
    !crc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    }

    #[test]
    fn round_trip_is_exact_for_every_type() {
        let a = Array {
            shape: vec![2, 3],
            data: ArrayData::F32(vec![1.5, -0.0, f32::MIN_POSITIVE, 3.0, 1e30, -7.25]),
        };
        let b = Array {
            shape: vec![3],
            data: ArrayData::I64(vec![0, -5, i64::MAX]),
        };
        let c = Array {
            shape: vec![2],
            data: ArrayData::Bool(vec![true, false]),
        };
        let d = Array {
            shape: vec![1],
            data: ArrayData::F64(vec![std::f64::consts::PI]),
        };
        let bytes = write_npz(&[("a", &a), ("b", &b), ("c", &c), ("d", &d)]);
        let back = read_npz(&bytes).unwrap();
        assert_eq!(back["a"], a);
        assert_eq!(back["b"], b);
        assert_eq!(back["c"], c);
        assert_eq!(back["d"], d);
    }

    #[test]
    fn npy_headers_are_what_numpy_writes() {
        let a = Array {
            shape: vec![4, 2],
            data: ArrayData::F32(vec![0.0; 8]),
        };
        let bytes = npy_bytes(&a);
        let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + header_len) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + header_len]).unwrap();
        assert!(header.starts_with("{'descr': '<f4', 'fortran_order': False, 'shape': (4, 2), }"));
        let one_d = npy_bytes(&Array {
            shape: vec![3],
            data: ArrayData::I64(vec![0; 3]),
        });
        assert!(
            std::str::from_utf8(&one_d[10..70])
                .unwrap()
                .contains("'shape': (3,), }")
        );
    }

    #[test]
    fn malformed_shapes_are_errors_not_panics() {
        // Each of these panicked in the slicing `&shape[1..find(')')]` or in the shape product.
        for (shape, why) in [
            (")", "no opening parenthesis: the slice 1..0"),
            (
                "é(3,)",
                "a multi-byte character where the parenthesis belongs",
            ),
            ("(é)", "a multi-byte character inside"),
            ("(3,", "no closing parenthesis"),
            ("", "nothing at all"),
            ("(-1,)", "a negative dimension"),
            ("(4294967296, 4294967296, 16)", "a product beyond usize"),
        ] {
            let header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
            let e = parse_npy(&npy_file(&header, &[0; 16])).unwrap_err();
            assert!(e.contains("shape"), "{why}: {e}");
        }
    }

    #[test]
    fn an_element_type_is_read_whole() {
        for (descr, why) in [
            ("'<f4junk'", "a type that starts as float32's"),
            ("'<f4 '", "float32's with a space"),
            ("'<f'", "a type shorter than three characters"),
        ] {
            let header = format!("{{'descr': {descr}, 'fortran_order': False, 'shape': (4,), }}");
            let e = parse_npy(&npy_file(&header, &[0; 16])).unwrap_err();
            assert!(e.contains("unsupported element type"), "{why}: {e}");
        }
        let header = "{'descr': <f4, 'fortran_order': False, 'shape': (4,), }";
        let e = parse_npy(&npy_file(header, &[0; 16])).unwrap_err();
        assert!(e.contains("malformed descr"), "{e}");
        let header = "{'descr': \"<f4\", 'fortran_order': False, 'shape': (4,), }";
        let a = parse_npy(&npy_file(header, &[0; 16])).unwrap();
        assert_eq!(a.data, ArrayData::F32(vec![0.0; 4]));
    }

    #[test]
    fn a_byte_count_beyond_usize_is_an_error_not_a_panic() {
        // 2^62 elements fit a usize; their 2^65 bytes do not.
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (4611686018427387904,), }";
        let e = parse_npy(&npy_file(header, &[0; 16])).unwrap_err();
        assert!(e.contains("4611686018427387904"), "{e}");
    }

    #[test]
    fn members_larger_than_the_archive_together_are_refused() {
        // A central directory that lists the one member many times would have the reader check
        // the same bytes again for every entry: quadratic work on a crafted file. The members
        // of a real archive occupy disjoint bytes, so their sizes add up to at most its length.
        let a = Array {
            shape: vec![1000],
            data: ArrayData::F32(vec![0.5; 1000]),
        };
        let bytes = write_npz(&[("a", &a)]);
        let eocd = bytes.len() - 22;
        let cd_offset = u32_at(&bytes, eocd + 16).unwrap() as usize;
        let record = bytes[cd_offset..eocd].to_vec();
        let copies = 50u16;
        let mut crafted = bytes[..cd_offset].to_vec();
        for _ in 0..copies {
            crafted.extend_from_slice(&record);
        }
        let mut end = bytes[eocd..].to_vec();
        end[8..10].copy_from_slice(&copies.to_le_bytes());
        end[10..12].copy_from_slice(&copies.to_le_bytes());
        end[12..16].copy_from_slice(&((record.len() * copies as usize) as u32).to_le_bytes());
        crafted.extend_from_slice(&end);
        let e = read_npz(&crafted).unwrap_err();
        assert!(e.contains("more bytes than the archive"), "{e}");
    }

    #[test]
    fn truncation_and_corruption_are_reported() {
        let a = Array {
            shape: vec![100],
            data: ArrayData::F32(vec![1.0; 100]),
        };
        let bytes = write_npz(&[("a", &a)]);
        let e = read_npz(&bytes[..bytes.len() / 2]).unwrap_err();
        assert!(e.contains("truncated") || e.contains("not a zip"), "{e}");
        let mut flipped = bytes.clone();
        flipped[200] ^= 0xFF;
        let e = read_npz(&flipped).unwrap_err();
        assert!(e.contains("CRC"), "{e}");
    }
}
