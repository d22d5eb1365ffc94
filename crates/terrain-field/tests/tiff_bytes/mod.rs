//! A hand assembler of minimal classic TIFF files, little- or big-endian, for the GeoTIFF
//! tests and the fuzz seeds: one uncompressed strip and whatever tags a test sets, so that
//! layouts our writer never produces (two samples, rotation, non-square pixels, ...) can be
//! fed to the reader.

#![allow(dead_code)]

/// A tag value.
#[derive(Debug, Clone)]
pub enum Val {
    /// TIFF SHORT values.
    Short(Vec<u16>),
    /// TIFF LONG values.
    Long(Vec<u32>),
    /// TIFF DOUBLE values.
    Double(Vec<f64>),
    /// TIFF ASCII text (a NUL is appended).
    Ascii(String),
    /// A raw field: type code, count and the value bytes in file order.
    Raw(u16, u32, Vec<u8>),
}

/// An encoded field: type code, count and value bytes.
type Field = (u16, u32, Vec<u8>);

/// A TIFF under construction.
#[derive(Debug, Clone)]
pub struct TiffBytes {
    /// Big-endian (`MM`) rather than little-endian (`II`).
    pub big_endian: bool,
    /// Tags other than the strip (tile) offset, which [`TiffBytes::build`] adds (with the
    /// byte count unless a test sets tag 279 or 325 itself).
    pub tags: Vec<(u16, Val)>,
    /// The one strip's (or tile's) bytes, in file byte order.
    pub data: Vec<u8>,
    /// Whether `data` is one tile (tags 324 and 325) rather than one strip (273 and 279).
    pub tiled: bool,
}

pub const WIDTH: u16 = 256;
pub const HEIGHT: u16 = 257;
pub const BITS: u16 = 258;
pub const COMPRESSION: u16 = 259;
pub const PHOTOMETRIC: u16 = 262;
pub const SAMPLES: u16 = 277;
pub const ROWS_PER_STRIP: u16 = 278;
pub const SAMPLE_FORMAT: u16 = 339;
pub const SCALE: u16 = 33550;
pub const TIEPOINT: u16 = 33922;
pub const TRANSFORM: u16 = 34264;
pub const GEOKEYS: u16 = 34735;
pub const NODATA: u16 = 42113;

impl TiffBytes {
    /// A `width x height` single-strip image of `bits`-bit samples of `format` (1 unsigned,
    /// 2 signed, 3 float) with the strip `data`, cell size 2 and upper-left corner (100, 210).
    pub fn new(
        big_endian: bool,
        width: u32,
        height: u32,
        bits: u16,
        format: u16,
        data: Vec<u8>,
    ) -> Self {
        let mut t = TiffBytes {
            big_endian,
            tags: Vec::new(),
            data,
            tiled: false,
        };
        t.set(WIDTH, Val::Long(vec![width]))
            .set(HEIGHT, Val::Long(vec![height]))
            .set(BITS, Val::Short(vec![bits]))
            .set(COMPRESSION, Val::Short(vec![1]))
            .set(PHOTOMETRIC, Val::Short(vec![1]))
            .set(SAMPLES, Val::Short(vec![1]))
            .set(ROWS_PER_STRIP, Val::Long(vec![height]))
            .set(SAMPLE_FORMAT, Val::Short(vec![format]))
            .set(SCALE, Val::Double(vec![2.0, 2.0, 0.0]))
            .set(
                TIEPOINT,
                Val::Double(vec![0.0, 0.0, 0.0, 100.0, 210.0, 0.0]),
            );
        t
    }

    /// Sets (or replaces) `tag`.
    pub fn set(&mut self, tag: u16, v: Val) -> &mut Self {
        self.tags.retain(|(t, _)| *t != tag);
        self.tags.push((tag, v));
        self
    }

    /// Removes `tag`.
    pub fn remove(&mut self, tag: u16) -> &mut Self {
        self.tags.retain(|(t, _)| *t != tag);
        self
    }

    fn u16b(&self, v: u16) -> [u8; 2] {
        if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    }

    fn u32b(&self, v: u32) -> [u8; 4] {
        if self.big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    }

    /// `(type, count, bytes)` of a value.
    fn encode(&self, v: &Val) -> Field {
        let be = self.big_endian;
        match v {
            Val::Short(s) => (
                3,
                s.len() as u32,
                s.iter().flat_map(|&x| self.u16b(x)).collect(),
            ),
            Val::Long(s) => (
                4,
                s.len() as u32,
                s.iter().flat_map(|&x| self.u32b(x)).collect(),
            ),
            Val::Double(s) => (
                12,
                s.len() as u32,
                s.iter()
                    .flat_map(|&x| if be { x.to_be_bytes() } else { x.to_le_bytes() })
                    .collect(),
            ),
            Val::Ascii(s) => {
                let mut b = s.as_bytes().to_vec();
                b.push(0);
                (2, b.len() as u32, b)
            }
            Val::Raw(ty, n, b) => (*ty, *n, b.clone()),
        }
    }

    /// The file: header, the directory (tags sorted) right after it, then the values that do
    /// not fit in an entry, then the strip.
    pub fn build(&self) -> Vec<u8> {
        let mut tags: Vec<(u16, Field)> = self
            .tags
            .iter()
            .map(|(t, v)| (*t, self.encode(v)))
            .collect();
        // A placeholder for the strip's (tile's) offset, patched below, and its size.
        let (offset_tag, size_tag) = if self.tiled { (324, 325) } else { (273, 279) };
        tags.push((offset_tag, (4, 1, vec![0; 4])));
        if !self.tags.iter().any(|(t, _)| *t == size_tag) {
            tags.push((size_tag, (4, 1, self.u32b(self.data.len() as u32).to_vec())));
        }
        tags.sort_by_key(|(t, _)| *t);
        let n = tags.len();
        let dir_len = 2 + 12 * n + 4;
        let mut extra_at = 8 + dir_len;
        let mut extra = Vec::new();
        let mut dir = Vec::new();
        dir.extend(self.u16b(n as u16));
        let mut strip_entry = 0;
        for (tag, (ty, count, bytes)) in &tags {
            dir.extend(self.u16b(*tag));
            dir.extend(self.u16b(*ty));
            dir.extend(self.u32b(*count));
            if *tag == offset_tag {
                strip_entry = dir.len();
            }
            if bytes.len() <= 4 {
                let mut b = bytes.clone();
                b.resize(4, 0);
                dir.extend(b);
            } else {
                dir.extend(self.u32b(extra_at as u32));
                extra.extend(bytes);
                extra_at += bytes.len();
                if extra_at % 2 == 1 {
                    extra.push(0);
                    extra_at += 1;
                }
            }
        }
        dir.extend([0; 4]);
        let data_at = self.u32b(extra_at as u32);
        dir[strip_entry..strip_entry + 4].copy_from_slice(&data_at);
        let mut out = Vec::new();
        out.extend(if self.big_endian { *b"MM" } else { *b"II" });
        out.extend(self.u16b(42));
        out.extend(self.u32b(8));
        out.extend(dir);
        out.extend(extra);
        out.extend(&self.data);
        out
    }
}

/// `u16` samples in the file's byte order.
pub fn u16_samples(v: &[u16], big_endian: bool) -> Vec<u8> {
    v.iter()
        .flat_map(|&x| {
            if big_endian {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        })
        .collect()
}

/// `f32` samples in the file's byte order.
pub fn f32_samples(v: &[f32], big_endian: bool) -> Vec<u8> {
    v.iter()
        .flat_map(|&x| {
            if big_endian {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        })
        .collect()
}

/// `f64` samples in the file's byte order.
pub fn f64_samples(v: &[f64], big_endian: bool) -> Vec<u8> {
    v.iter()
        .flat_map(|&x| {
            if big_endian {
                x.to_be_bytes()
            } else {
                x.to_le_bytes()
            }
        })
        .collect()
}
