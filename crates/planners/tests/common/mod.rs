//! Shared helpers of the planners' integration tests.

use planners::GoMap;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use terrain_field::GeoRef;

/// A random map: `ncols x nrows` cells, NO-GO blobs (discs and rectangles) and scattered
/// cells until about `frac` of the map is NO-GO.
pub fn random_map(ncols: usize, nrows: usize, frac: f64, seed: u64) -> GoMap {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = ncols * nrows;
    let mut go = vec![true; n];
    let target = (frac * n as f64).round() as usize;
    let mut blocked = 0;
    let block = |go: &mut Vec<bool>, c: i64, r: i64, blocked: &mut usize| {
        if c >= 0 && r >= 0 && (c as usize) < ncols && (r as usize) < nrows {
            let i = r as usize * ncols + c as usize;
            if go[i] {
                go[i] = false;
                *blocked += 1;
            }
        }
    };
    while blocked < target {
        let (c0, r0) = (
            rng.random_range(0..ncols) as i64,
            rng.random_range(0..nrows) as i64,
        );
        match rng.random_range(0..4) {
            0 => block(&mut go, c0, r0, &mut blocked),
            1 => {
                let rad = rng.random_range(1.0..3.5f64);
                let k = rad.ceil() as i64;
                for dr in -k..=k {
                    for dc in -k..=k {
                        if ((dc * dc + dr * dr) as f64) <= rad * rad && blocked < target {
                            block(&mut go, c0 + dc, r0 + dr, &mut blocked);
                        }
                    }
                }
            }
            _ => {
                let (w, h) = (rng.random_range(1..5i64), rng.random_range(1..5i64));
                for dr in 0..h {
                    for dc in 0..w {
                        if blocked < target {
                            block(&mut go, c0 + dc, r0 + dr, &mut blocked);
                        }
                    }
                }
            }
        }
    }
    let cs = [0.5, 1.0, 2.5][rng.random_range(0..3)];
    let geo = GeoRef {
        xll: rng.random_range(-100.0..100.0),
        yll: rng.random_range(-100.0..100.0),
        cellsize: cs,
        nodata: -9999.0,
    };
    GoMap::from_mask(ncols, nrows, geo, go).expect("mask")
}
