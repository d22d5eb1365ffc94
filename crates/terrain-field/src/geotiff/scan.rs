//! A light pass over a TIFF's header and first directory before the `tiff` decoder sees it:
//! every tag must declare no more value bytes than the file holds. The decoder reserves
//! room for a tag's declared values before it reads them, so without this pass a 100-byte
//! file declaring 10^8 values would make it allocate hundreds of megabytes.

use std::path::Path;

use super::raster_error;
use crate::error::Result;

/// The byte order and offset width of a TIFF file.
#[derive(Debug, Clone, Copy)]
struct Format {
    big_endian: bool,
    bigtiff: bool,
}

impl Format {
    fn u16_at(self, b: &[u8], at: usize) -> Option<u16> {
        let s: [u8; 2] = b.get(at..at.checked_add(2)?)?.try_into().ok()?;
        Some(if self.big_endian {
            u16::from_be_bytes(s)
        } else {
            u16::from_le_bytes(s)
        })
    }

    fn u32_at(self, b: &[u8], at: usize) -> Option<u32> {
        let s: [u8; 4] = b.get(at..at.checked_add(4)?)?.try_into().ok()?;
        Some(if self.big_endian {
            u32::from_be_bytes(s)
        } else {
            u32::from_le_bytes(s)
        })
    }

    fn u64_at(self, b: &[u8], at: usize) -> Option<u64> {
        let s: [u8; 8] = b.get(at..at.checked_add(8)?)?.try_into().ok()?;
        Some(if self.big_endian {
            u64::from_be_bytes(s)
        } else {
            u64::from_le_bytes(s)
        })
    }
}

/// Bytes of one value of TIFF field type `ty`, `None` for a type the decoder does not know
/// (it skips such tags without reading them).
fn type_size(ty: u16) -> Option<u64> {
    match ty {
        1 | 2 | 6 | 7 => Some(1),
        3 | 8 => Some(2),
        4 | 9 | 11 | 13 => Some(4),
        5 | 10 | 12 | 16 | 17 | 18 => Some(8),
        _ => None,
    }
}

/// Refuses `bytes` unless they start with a TIFF header whose first directory lies inside
/// the file and whose tags each declare at most as many value bytes as the file holds.
pub(super) fn check_first_directory(bytes: &[u8], path: &Path) -> Result<()> {
    let err = |m: String| raster_error(path, m);
    let len = bytes.len() as u64;
    let big_endian = match bytes.get(..2) {
        Some(b"II") => false,
        Some(b"MM") => true,
        _ => {
            return Err(err(
                "not a TIFF file: it does not start with the byte-order mark `II` or `MM`".into(),
            ));
        }
    };
    let probe = Format {
        big_endian,
        bigtiff: false,
    };
    let fmt = match probe.u16_at(bytes, 2) {
        Some(42) => probe,
        Some(43) => Format {
            bigtiff: true,
            ..probe
        },
        Some(v) => {
            return Err(err(format!(
                "not a TIFF file: version {v} after the byte-order mark (42 is TIFF, 43 BigTIFF)"
            )));
        }
        None => return Err(err("not a TIFF file: the header is cut short".into())),
    };
    let short = || {
        err(format!(
            "the TIFF header is cut short (the file has {len} bytes)"
        ))
    };
    let ifd = if fmt.bigtiff {
        fmt.u64_at(bytes, 8).ok_or_else(short)?
    } else {
        u64::from(fmt.u32_at(bytes, 4).ok_or_else(short)?)
    };
    let (count_bytes, entry_bytes) = if fmt.bigtiff { (8u64, 20u64) } else { (2, 12) };
    let outside = || {
        err(format!(
            "the first image directory at byte {ifd} lies outside the file of {len} bytes"
        ))
    };
    let at = usize::try_from(ifd).map_err(|_| outside())?;
    let entries = if fmt.bigtiff {
        fmt.u64_at(bytes, at).ok_or_else(outside)?
    } else {
        u64::from(fmt.u16_at(bytes, at).ok_or_else(outside)?)
    };
    let dir_end = entries
        .checked_mul(entry_bytes)
        .and_then(|b| b.checked_add(ifd + count_bytes));
    if dir_end.is_none_or(|end| end > len) {
        return Err(err(format!(
            "the first image directory at byte {ifd} declares {entries} tags, more than the file \
             of {len} bytes holds"
        )));
    }
    // `dir_end <= len`, so every entry below lies inside `bytes`.
    let first = at + count_bytes as usize;
    for k in 0..entries as usize {
        let e = first + k * entry_bytes as usize;
        let (Some(tag), Some(ty)) = (fmt.u16_at(bytes, e), fmt.u16_at(bytes, e + 2)) else {
            return Err(outside());
        };
        let count = if fmt.bigtiff {
            fmt.u64_at(bytes, e + 4)
        } else {
            fmt.u32_at(bytes, e + 4).map(u64::from)
        }
        .ok_or_else(outside)?;
        let Some(size) = type_size(ty) else {
            continue;
        };
        let need = count.checked_mul(size);
        if need.is_none_or(|n| n > len) {
            return Err(err(format!(
                "tag {tag} declares {count} values of {size} bytes, more than the file's {len} \
                 bytes"
            )));
        }
    }
    Ok(())
}
