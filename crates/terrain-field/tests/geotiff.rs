//! Single-band GeoTIFF rasters: `.asc` and GeoTIFF give equal grids for every sample type
//! and compression written, hand-assembled files (both byte orders) are placed where their
//! tags say, and every refused layout is refused with a message naming its cause, oversized
//! headers before anything is allocated.

use std::path::Path;
use std::time::{Duration, Instant};

use ormp_core::CoreError;
use terrain_field::asc::{format_asc, parse_asc, read_asc, read_id_map, write_asc};
use terrain_field::geotiff::{
    GeoTiffOptions, NODATA_FOR_NAN, SampleType, TiffCompression, format_geotiff, parse_geotiff,
    parse_geotiff_ids, read_geotiff, read_geotiff_ids, write_geotiff, write_geotiff_with,
};
use terrain_field::raster::{read_height_raster, read_id_raster};
use terrain_field::{FieldError, GeoRef, Grid};

mod tiff_bytes;
use tiff_bytes::{TiffBytes, Val, f32_samples, f64_samples, u16_samples};

fn mem() -> &'static Path {
    Path::new("t.tif")
}

/// The message of the `FieldError::Raster` that parsing `bytes` gives.
fn refusal(bytes: &[u8]) -> String {
    match parse_geotiff(bytes, mem()) {
        Err(FieldError::Raster { path, message }) => {
            assert_eq!(path, mem());
            message
        }
        other => panic!("expected a raster error, got {other:?}"),
    }
}

/// A 7 x 5 height grid with two NODATA cells; `exact32` keeps every value an `f32` and an
/// `i16` (whole numbers), else values use all of `f64`'s bits.
fn heights(geo: GeoRef, exact32: bool) -> Grid<f64> {
    let mut g = Grid::from_fn(7, 5, geo, |c, r| {
        if exact32 {
            (c as f64) * 3.0 - (r as f64) * 11.0 + 100.0
        } else {
            (c as f64 * 0.7).sin() * 1e-3 + r as f64 / 3.0
        }
    })
    .expect("grid");
    *g.get_mut(2, 1).expect("cell") = geo.nodata;
    *g.get_mut(6, 4).expect("cell") = geo.nodata;
    g
}

const COMPRESSIONS: [TiffCompression; 4] = [
    TiffCompression::None,
    TiffCompression::Lzw,
    TiffCompression::Deflate,
    TiffCompression::PackBits,
];

#[test]
fn asc_and_geotiff_round_trip_to_equal_grids() {
    let dir = tempfile::tempdir().expect("tempdir");
    let nice = GeoRef {
        xll: 500.0,
        yll: 4000.0,
        cellsize: 2.5,
        nodata: -9999.0,
    };
    // 0.3 + 5 * 0.1 - 5 * 0.1 is not 0.3 in f64: the writer then ties the lower-left corner.
    let awkward = GeoRef {
        xll: -3.25,
        yll: 0.3,
        cellsize: 0.1,
        nodata: -32768.0,
    };
    for (sample, exact32) in [
        (SampleType::F64, false),
        (SampleType::F32, true),
        (SampleType::I16, true),
    ] {
        for geo in [nice, awkward] {
            for compression in COMPRESSIONS {
                let g = heights(geo, exact32);
                let asc = dir.path().join("h.asc");
                let tif = dir.path().join("h.tif");
                write_asc(&asc, &g).expect("asc");
                let opts = GeoTiffOptions {
                    sample,
                    compression,
                };
                write_geotiff_with(&tif, &g, &opts).expect("tif");
                let from_asc = read_asc(&asc).expect("read asc");
                let from_tif = read_geotiff(&tif).expect("read tif");
                assert_eq!(from_tif, from_asc, "{sample:?} {compression:?} {geo:?}");
                assert_eq!(from_tif, g);
                assert_eq!(read_height_raster(&tif).expect("dispatch"), g);
                assert_eq!(read_height_raster(&asc).expect("dispatch"), g);
                // And back: the GeoTIFF's grid written as .asc is the same text.
                assert_eq!(format_asc(&from_tif), format_asc(&g));
            }
        }
    }
}

#[test]
fn the_default_writer_is_exact_f64_and_ties_the_upper_left_corner() {
    let dir = tempfile::tempdir().expect("tempdir");
    let geo = GeoRef {
        xll: 500.0,
        yll: 4000.0,
        cellsize: 2.5,
        nodata: -9999.0,
    };
    let g = heights(geo, false);
    let tif = dir.path().join("h.tif");
    write_geotiff(&tif, &g).expect("write");
    assert_eq!(read_geotiff(&tif).expect("read"), g);
    let bytes = std::fs::read(&tif).expect("bytes");
    let mut dec = tiff::decoder::Decoder::new(std::io::Cursor::new(&bytes[..])).expect("tiff");
    let tie = dec
        .get_tag_f64_vec(tiff::tags::Tag::ModelTiepointTag)
        .expect("tie");
    assert_eq!(tie, vec![0.0, 0.0, 0.0, 500.0, 4012.5, 0.0]);
    let scale = dec
        .get_tag_f64_vec(tiff::tags::Tag::ModelPixelScaleTag)
        .expect("scale");
    assert_eq!(scale, vec![2.5, 2.5, 0.0]);
    let nodata = dec
        .get_tag_ascii_string(tiff::tags::Tag::GdalNodata)
        .expect("nodata");
    assert_eq!(nodata, "-9999");
    assert_eq!(dec.get_tag_u32(tiff::tags::Tag::Compression).expect("c"), 8);
    assert_eq!(
        dec.get_tag_u32(tiff::tags::Tag::SampleFormat).expect("f"),
        3
    );
    // Where `yll + 5 * 0.1 - 5 * 0.1` is not `yll` (0.3), the lower-left corner is tied.
    let geo = GeoRef {
        xll: -3.25,
        yll: 0.3,
        cellsize: 0.1,
        nodata: -9999.0,
    };
    let g = heights(geo, false);
    write_geotiff(&tif, &g).expect("write");
    assert_eq!(read_geotiff(&tif).expect("read").geo().yll, 0.3);
    let bytes = std::fs::read(&tif).expect("bytes");
    let mut dec = tiff::decoder::Decoder::new(std::io::Cursor::new(&bytes[..])).expect("tiff");
    let tie = dec
        .get_tag_f64_vec(tiff::tags::Tag::ModelTiepointTag)
        .expect("tie");
    assert_eq!(tie, vec![0.0, 5.0, 0.0, -3.25, 0.3, 0.0]);
}

#[test]
fn id_maps_round_trip_as_u8_and_i32() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (sample, nodata) in [(SampleType::U8, 255.0), (SampleType::I32, -9999.0)] {
        let geo = GeoRef {
            xll: 0.0,
            yll: 0.0,
            cellsize: 10.0,
            nodata,
        };
        let f = Grid::from_fn(5, 4, geo, |c, r| {
            if (c, r) == (4, 0) {
                nodata
            } else {
                ((c + 2 * r) % 6 + 1) as f64
            }
        })
        .expect("grid");
        let asc = dir.path().join("ids.asc");
        let tif = dir.path().join("ids.tif");
        write_asc(&asc, &f).expect("asc");
        let opts = GeoTiffOptions {
            sample,
            compression: TiffCompression::Lzw,
        };
        write_geotiff_with(&tif, &f, &opts).expect("tif");
        let from_asc = read_id_map(&asc).expect("asc ids");
        let from_tif = read_geotiff_ids(&tif).expect("tif ids");
        assert_eq!(from_tif, from_asc, "{sample:?}");
        assert_eq!(read_id_raster(&tif).expect("dispatch"), from_asc);
        assert_eq!(read_id_raster(&asc).expect("dispatch"), from_asc);
        assert_eq!(from_tif.get(0, 0), Some(&1));
        assert_eq!(from_tif.get(3, 2), Some(&2));
        assert_eq!(from_tif.get(4, 0), Some(&(nodata as i32)));
        assert_eq!(from_tif.geo().nodata, nodata);
    }
}

/// A 3 x 2 `u16` raster: north row 1 2 3, south row 4 5 NODATA (65535).
fn u16_file(big_endian: bool) -> TiffBytes {
    let data = u16_samples(&[1, 2, 3, 4, 5, 65535], big_endian);
    let mut t = TiffBytes::new(big_endian, 3, 2, 16, 1, data);
    t.set(tiff_bytes::NODATA, Val::Ascii("65535".into()));
    t
}

#[test]
fn hand_assembled_tiffs_of_both_byte_orders_are_placed_by_their_tags() {
    for big_endian in [false, true] {
        let bytes = u16_file(big_endian).build();
        assert_eq!(&bytes[..2], if big_endian { b"MM" } else { b"II" });
        let g = parse_geotiff(&bytes, mem()).expect("valid");
        assert_eq!((g.ncols(), g.nrows()), (3, 2));
        assert_eq!(
            *g.geo(),
            GeoRef {
                xll: 100.0,
                yll: 206.0,
                cellsize: 2.0,
                nodata: 65535.0
            }
        );
        // Row 0 is the south row, the file's last.
        assert_eq!(g.data(), &[4.0, 5.0, 65535.0, 1.0, 2.0, 3.0]);
        assert!(g.is_nodata(g.data()[2]));
        assert_eq!(g.cell_center(0, 0), [101.0, 207.0]);
        // The same raster as .asc gives the same grid.
        let asc = "ncols 3\nnrows 2\nxllcorner 100\nyllcorner 206\ncellsize 2\n\
                   NODATA_value 65535\n1 2 3\n4 5 65535\n";
        assert_eq!(parse_asc(asc, Path::new("t.asc")).expect("asc"), g);
        // f64 samples, and a tie point at raster (1, 2) = the lower-left of cell column 1.
        let data = f64_samples(&[0.5, -1.25, 2.0, 1e-300, 7.0, 8.0], big_endian);
        let mut t = TiffBytes::new(big_endian, 3, 2, 64, 3, data);
        t.set(
            tiff_bytes::TIEPOINT,
            Val::Double(vec![1.0, 2.0, 0.0, 102.0, 206.0, 0.0]),
        );
        let g = parse_geotiff(&t.build(), mem()).expect("valid f64");
        assert_eq!(
            (g.geo().xll, g.geo().yll, g.geo().nodata),
            (100.0, 206.0, -9999.0)
        );
        assert_eq!(g.data(), &[1e-300, 7.0, 8.0, 0.5, -1.25, 2.0]);
    }
}

#[test]
fn tiles_and_gdal_style_predicted_lzw_strips_are_read() {
    // One 16 x 16 tile holding a 3 x 2 raster in its upper-left corner.
    for big_endian in [false, true] {
        let mut tile = vec![0u16; 256];
        tile[..3].copy_from_slice(&[1, 2, 3]);
        tile[16..19].copy_from_slice(&[4, 5, 6]);
        let mut t = TiffBytes::new(big_endian, 3, 2, 16, 1, u16_samples(&tile, big_endian));
        t.tiled = true;
        t.remove(tiff_bytes::ROWS_PER_STRIP)
            .set(322, Val::Short(vec![16]))
            .set(323, Val::Short(vec![16]));
        let g = parse_geotiff(&t.build(), mem()).expect("tiled");
        assert_eq!(g.data(), &[4.0, 5.0, 6.0, 1.0, 2.0, 3.0]);
        assert_eq!((g.geo().xll, g.geo().yll), (100.0, 206.0));
    }
    // LZW with the horizontal predictor (GDAL's PREDICTOR=2), written by the tiff crate.
    let samples: Vec<i16> = (0..20).map(|k| (k * k) as i16 - 50).collect();
    let mut out = std::io::Cursor::new(Vec::new());
    let mut enc = tiff::encoder::TiffEncoder::new(&mut out)
        .expect("encoder")
        .with_compression(tiff::encoder::Compression::Lzw)
        .with_predictor(tiff::encoder::Predictor::Horizontal);
    let mut image = enc
        .new_image::<tiff::encoder::colortype::GrayI16>(5, 4)
        .expect("image");
    let dir = image.encoder();
    dir.write_tag(tiff::tags::Tag::ModelPixelScaleTag, &[0.5, 0.5, 0.0][..])
        .expect("scale");
    dir.write_tag(
        tiff::tags::Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, 10.0, 22.0, 0.0][..],
    )
    .expect("tie");
    image.write_data(&samples).expect("data");
    let g = parse_geotiff(out.get_ref(), mem()).expect("predicted lzw");
    assert_eq!(
        (g.geo().xll, g.geo().yll, g.geo().cellsize),
        (10.0, 20.0, 0.5)
    );
    // Row 0 is the file's last row: samples 15..20.
    let south: Vec<f64> = (15..20).map(|k| f64::from((k * k) as i16 - 50)).collect();
    assert_eq!(&g.data()[..5], &south[..]);
    assert_eq!(g.get(0, 3), Some(&-50.0));
}

#[test]
fn bigtiff_files_are_read() {
    let mut out = std::io::Cursor::new(Vec::new());
    let mut enc = tiff::encoder::TiffEncoder::new_big(&mut out).expect("encoder");
    let mut image = enc
        .new_image::<tiff::encoder::colortype::Gray32Float>(2, 2)
        .expect("image");
    let dir = image.encoder();
    dir.write_tag(tiff::tags::Tag::ModelPixelScaleTag, &[4.0, 4.0, 0.0][..])
        .expect("scale");
    dir.write_tag(
        tiff::tags::Tag::ModelTiepointTag,
        &[0.0, 0.0, 0.0, -8.0, 8.0, 0.0][..],
    )
    .expect("tie");
    image.write_data(&[1.0, 2.0, 3.0, 4.5]).expect("data");
    assert_eq!(&out.get_ref()[..4], b"II+\0");
    let g = parse_geotiff(out.get_ref(), mem()).expect("bigtiff");
    assert_eq!(
        (g.geo().xll, g.geo().yll, g.geo().cellsize),
        (-8.0, 0.0, 4.0)
    );
    assert_eq!(g.data(), &[3.0, 4.5, 1.0, 2.0]);
}

#[test]
fn pixel_is_point_moves_the_corner_half_a_cell_and_transforms_without_rotation_are_read() {
    let mut t = u16_file(false);
    t.set(
        tiff_bytes::GEOKEYS,
        Val::Short(vec![1, 1, 0, 1, 1025, 0, 1, 2]),
    );
    let g = parse_geotiff(&t.build(), mem()).expect("point");
    // The tie point (100, 210) is the centre of the upper-left cell.
    assert_eq!((g.geo().xll, g.geo().yll), (99.0, 207.0));
    t.set(
        tiff_bytes::GEOKEYS,
        Val::Short(vec![1, 1, 0, 2, 1024, 0, 1, 1, 1025, 0, 1, 1]),
    );
    let g = parse_geotiff(&t.build(), mem()).expect("area");
    assert_eq!((g.geo().xll, g.geo().yll), (100.0, 206.0));
    let m = vec![
        2.0, 0.0, 0.0, 100.0, 0.0, -2.0, 0.0, 210.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let mut t = u16_file(true);
    t.remove(tiff_bytes::SCALE)
        .remove(tiff_bytes::TIEPOINT)
        .set(tiff_bytes::TRANSFORM, Val::Double(m));
    let g = parse_geotiff(&t.build(), mem()).expect("transform");
    assert_eq!(
        (g.geo().xll, g.geo().yll, g.geo().cellsize),
        (100.0, 206.0, 2.0)
    );
}

#[test]
fn nan_nodata_becomes_the_asc_default_and_f32_nodata_compares_in_f32() {
    let data = f32_samples(&[1.5, f32::NAN, 3.0, 4.0], false);
    let mut t = TiffBytes::new(false, 2, 2, 32, 3, data);
    t.set(tiff_bytes::NODATA, Val::Ascii("nan".into()));
    let g = parse_geotiff(&t.build(), mem()).expect("nan nodata");
    assert_eq!(g.geo().nodata, NODATA_FOR_NAN);
    assert_eq!(g.data(), &[3.0, 4.0, 1.5, NODATA_FOR_NAN]);
    assert!(g.is_nodata(g.data()[3]));
    // A valid cell holding -9999 would be taken for NODATA: refused.
    let data = f32_samples(&[1.5, f32::NAN, -9999.0, 4.0], false);
    t.data = data;
    let m = refusal(&t.build());
    assert_eq!(
        m,
        "cell (col 0, row 1 from the north) holds -9999, the value that stands for the file's \
         GDAL_NODATA NaN in ORMP grids; choose another GDAL_NODATA"
    );
    // GDAL_NODATA in decimal that is no f32 exactly still marks the f32 cells nearest it.
    t.data = f32_samples(&[-3.4e38, 2.0, 3.0, 4.0], false);
    t.set(tiff_bytes::NODATA, Val::Ascii(" -3.4e38\n".into()));
    let g = parse_geotiff(&t.build(), mem()).expect("f32 nodata");
    assert_eq!(g.geo().nodata, -3.4e38);
    assert_eq!(g.data(), &[3.0, 4.0, -3.4e38, 2.0]);
    // NaN cells without a NaN NODATA are refused, naming the cell.
    t.data = f32_samples(&[1.0, 2.0, 3.0, f32::NAN], false);
    t.remove(tiff_bytes::NODATA);
    assert_eq!(
        refusal(&t.build()),
        "cell (col 1, row 1 from the north) is NaN, not a finite number; mark missing cells \
         with GDAL_NODATA (this file's is -9999)"
    );
}

#[test]
fn every_refused_layout_names_its_cause() {
    let check = |t: &TiffBytes, want: &str| {
        let m = refusal(&t.build());
        assert!(m.contains(want), "expected `{want}` in `{m}`");
    };
    let base = u16_file(false);
    let mut t = base.clone();
    t.set(tiff_bytes::SAMPLES, Val::Short(vec![2]))
        .set(tiff_bytes::BITS, Val::Short(vec![16, 16]))
        .set(tiff_bytes::SAMPLE_FORMAT, Val::Short(vec![1, 1]));
    t.data = u16_samples(&[0; 12], false);
    check(&t, "SamplesPerPixel = 2: ORMP reads single-band rasters");
    let mut t = base.clone();
    t.set(tiff_bytes::SCALE, Val::Double(vec![2.0, 3.0, 0.0]));
    check(&t, "non-square pixels of 2 x 3");
    let mut t = base.clone();
    t.set(tiff_bytes::SCALE, Val::Double(vec![2.0, -2.0, 0.0]));
    check(&t, "the pixel height -2 is negative, a south-up raster");
    let rotated = vec![
        2.0, 0.5, 0.0, 100.0, 0.5, -2.0, 0.0, 210.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0,
    ];
    let mut t = base.clone();
    t.remove(tiff_bytes::SCALE)
        .remove(tiff_bytes::TIEPOINT)
        .set(tiff_bytes::TRANSFORM, Val::Double(rotated.clone()));
    check(
        &t,
        "ModelTransformationTag (34264) rotates or shears the raster (terms [0][1] = 0.5",
    );
    let mut t = base.clone();
    t.set(tiff_bytes::TRANSFORM, Val::Double(rotated));
    check(
        &t,
        "has both a ModelTransformationTag (34264) and a ModelPixelScaleTag",
    );
    let mut t = base.clone();
    t.remove(tiff_bytes::SCALE).remove(tiff_bytes::TIEPOINT);
    check(
        &t,
        "not georeferenced: it has neither ModelPixelScaleTag (33550)",
    );
    let mut t = base.clone();
    t.remove(tiff_bytes::TIEPOINT);
    check(
        &t,
        "has a ModelPixelScaleTag (33550) but no ModelTiepointTag (33922)",
    );
    let mut t = base.clone();
    t.remove(tiff_bytes::SCALE);
    check(
        &t,
        "has a ModelTiepointTag (33922) but no ModelPixelScaleTag (33550)",
    );
    let mut t = base.clone();
    let two = vec![
        0.0, 0.0, 0.0, 100.0, 210.0, 0.0, 3.0, 2.0, 0.0, 106.0, 206.0, 0.0,
    ];
    t.set(tiff_bytes::TIEPOINT, Val::Double(two));
    check(
        &t,
        "holds 2 tie points; ORMP reads one tie point with a pixel scale",
    );
    let mut t = base.clone();
    t.set(
        tiff_bytes::GEOKEYS,
        Val::Short(vec![1, 1, 0, 1, 1025, 0, 1, 3]),
    );
    check(
        &t,
        "GTRasterTypeGeoKey (1025) = 3 is neither RasterPixelIsArea (1) nor",
    );
    let mut t = base.clone();
    t.set(
        tiff_bytes::GEOKEYS,
        Val::Short(vec![1, 1, 0, 2, 1025, 0, 1, 1]),
    );
    check(&t, "declares 2 keys but holds only 8 values");
    let mut t = base.clone();
    t.set(tiff_bytes::BITS, Val::Short(vec![64]));
    t.data = vec![0; 48];
    check(&t, "unsupported sample format: unsigned integer of 64 bits");
    let mut t = base.clone();
    t.set(tiff_bytes::SAMPLE_FORMAT, Val::Short(vec![3]));
    check(&t, "unsupported sample format: floating-point of 16 bits");
    let mut t = base.clone();
    t.set(tiff_bytes::PHOTOMETRIC, Val::Short(vec![0]));
    check(
        &t,
        "PhotometricInterpretation WhiteIsZero (0): the decoder would invert",
    );
    let mut t = base.clone();
    t.set(tiff_bytes::COMPRESSION, Val::Short(vec![7]));
    check(
        &t,
        "compression 7 is not supported: ORMP reads uncompressed (1), LZW (5)",
    );
    let mut t = base.clone();
    t.set(tiff_bytes::NODATA, Val::Ascii("none".into()));
    check(&t, "GDAL_NODATA (42113): `none` is not a number (nor nan)");
    assert_eq!(
        refusal(b"P6\n3 2\n255\n"),
        "not a TIFF file: it does not start with the byte-order mark `II` or `MM`"
    );
}

#[test]
fn id_maps_refuse_fractions_and_values_beyond_i32() {
    let data = f32_samples(&[1.0, 2.5, 3.0, 4.0], false);
    let t = TiffBytes::new(false, 2, 2, 32, 3, data);
    match parse_geotiff_ids(&t.build(), mem()) {
        Err(FieldError::Raster { message, .. }) => assert_eq!(
            message,
            "cell (col 1, row 0 from the north) holds 2.5, not an integer ID"
        ),
        other => panic!("{other:?}"),
    }
    let data: Vec<u8> = [7u32, 3_000_000_000, 1, 2]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    let t = TiffBytes::new(false, 2, 2, 32, 1, data);
    let e = parse_geotiff_ids(&t.build(), mem()).expect_err("beyond i32");
    assert!(
        e.to_string()
            .contains("holds 3000000000, not an integer ID"),
        "{e}"
    );
    let mut t = u16_file(false);
    t.set(tiff_bytes::NODATA, Val::Ascii("-0.5".into()));
    let e = parse_geotiff_ids(&t.build(), mem()).expect_err("fractional nodata");
    assert_eq!(
        e.to_string(),
        "t.tif: GDAL_NODATA -0.5 is not an integer; an ID map needs an integer NODATA"
    );
}

/// Asserts that `f` returns quickly (no allocation of the requested size happened).
fn quickly<T>(f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let out = f();
    assert!(
        t.elapsed() < Duration::from_secs(2),
        "took {:?}",
        t.elapsed()
    );
    out
}

#[test]
fn a_header_claiming_ten_billion_cells_is_refused_before_allocating() {
    for big_endian in [false, true] {
        let t = TiffBytes::new(big_endian, 100_000, 100_000, 8, 1, vec![0; 16]);
        let e = quickly(|| parse_geotiff(&t.build(), mem())).expect_err("too large");
        assert!(
            matches!(e, FieldError::Core(CoreError::TooLarge { .. })),
            "{e:?}"
        );
        let m = e.to_string();
        assert!(
            m.contains("a GeoTIFF raster of 100000 x 100000 cells") && m.contains("would need"),
            "{m}"
        );
    }
}

#[test]
fn a_raster_larger_than_its_bytes_can_decode_to_is_refused() {
    // Uncompressed: 1000 x 1000 u8 cells need a million bytes of samples.
    let t = TiffBytes::new(false, 1000, 1000, 8, 1, vec![0; 100]);
    let bytes = t.build();
    assert_eq!(
        refusal(&bytes),
        format!(
            "the header claims 1000 x 1000 cells of 1-byte samples, more than the file's {} \
             bytes can decode to with compression 1 (at most 1 decoded bytes per byte)",
            bytes.len()
        )
    );
    // Deflate: at most 1032 decoded bytes per byte.
    let mut t = TiffBytes::new(false, 4000, 4000, 8, 1, vec![0; 100]);
    t.set(tiff_bytes::COMPRESSION, Val::Short(vec![8]));
    assert!(refusal(&t.build()).contains("(at most 1032 decoded bytes per byte)"));
    // An LZW file of a megabyte may claim 1.6e9 cells by its size; the budget refuses them.
    let mut t = TiffBytes::new(false, 40_000, 40_000, 8, 1, vec![0; 1 << 20]);
    t.set(tiff_bytes::COMPRESSION, Val::Short(vec![5]));
    let e = quickly(|| parse_geotiff(&t.build(), mem())).expect_err("budget");
    assert!(
        matches!(e, FieldError::Core(CoreError::TooLarge { .. })),
        "{e:?}"
    );
}

#[test]
fn a_tag_declaring_more_values_than_the_file_holds_is_refused_before_reading() {
    let mut t = u16_file(false);
    t.set(50000, Val::Raw(12, 100_000_000, vec![0; 8]));
    let m = quickly(|| refusal(&t.build()));
    assert!(
        m.starts_with("tag 50000 declares 100000000 values of 8 bytes, more than the file's"),
        "{m}"
    );
}

#[test]
fn writers_refuse_cells_their_sample_type_cannot_hold() {
    let geo = GeoRef::with_cellsize(1.0);
    let g = Grid::from_fn(3, 2, geo, |c, r| (c * 150 + r) as f64).expect("grid");
    let u8s = GeoTiffOptions {
        sample: SampleType::U8,
        compression: TiffCompression::None,
    };
    let e = format_geotiff(&g, &u8s).expect_err("300 in u8");
    assert_eq!(
        e.to_string(),
        "<memory>: cell (col 2, row 1 from the south) = 301 is not an integer in u8's range \
         0..=255; choose another sample type (or a NODATA value in range)"
    );
    let g = Grid::from_fn(2, 2, geo, |c, _| if c == 1 { 1e39 } else { 0.0 }).expect("grid");
    let f32s = GeoTiffOptions {
        sample: SampleType::F32,
        compression: TiffCompression::None,
    };
    let e = format_geotiff(&g, &f32s).expect_err("1e39 in f32");
    assert!(
        e.to_string()
            .contains("= 1000000000000000000000000000000000000000 overflows f32"),
        "{e}"
    );
}
