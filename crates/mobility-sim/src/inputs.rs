//! The input schema of the maximum-speed simulator: Table 4.2's seven inputs (names, units,
//! bounds, scales), read from `fixtures/tables/table_4_2.ron` (compiled in). Every layer
//! that sweeps, trains on, transforms or reports these inputs takes them from here.

use std::path::Path;

use ormp_core::schema::{DesignStream, InputSchema};
use ormp_core::streams::{Streams, domains};

/// RON text of the Table 4.2 schema.
pub const TABLE_4_2_RON: &str = include_str!("../../../fixtures/tables/table_4_2.ron");

/// Input names of Table 4.2 in the simulator's order (the dissertation's shifted labels
/// corrected: `cohesion` 0-1000 Pa, `friction_angle` 22.5-37.5 deg, `janosi_k`
/// 0.001-0.05 m); equal to the names of [`table_4_2`] (tested).
pub const TABLE_4_2_INPUTS: [&str; 7] = [
    "slope_deg",
    "k_phi",
    "k_c",
    "n",
    "cohesion",
    "friction_angle",
    "janosi_k",
];

/// The output of the maximum-speed simulator.
pub const MAX_SPEED: &str = "max_speed";
/// Its unit.
pub const MAX_SPEED_UNIT: &str = "m/s";

/// The Table 4.2 input schema (slope and soil parameters, `k_phi` and `k_c` on a log10
/// scale).
pub fn table_4_2() -> InputSchema {
    InputSchema::from_ron_str(TABLE_4_2_RON, Path::new("fixtures/tables/table_4_2.ron"))
        .expect("the compiled-in Table 4.2 schema is valid (tested)")
}

/// `n` rows of a Latin hypercube over the Table 4.2 schema (uniform in each input's scale,
/// log-uniform `k_phi` and `k_c`), drawn from the seed's `sweep` stream: the design of
/// `ormp sim sweep` and of the simulator tests. Rows as vectors, for per-row use.
pub fn sweep_rows(n: usize, seed: u64) -> Vec<Vec<f64>> {
    sweep_rows_over(&table_4_2(), n, seed)
}

/// [`sweep_rows`] over another box of the same inputs (e.g. Table 4.2 with `n` widened to
/// cover Table 4.3's soils, see [`InputSchema::with_bounds`]): the rows of
/// [`sweep_design`], collected.
pub fn sweep_rows_over(schema: &InputSchema, n: usize, seed: u64) -> Vec<Vec<f64>> {
    sweep_design(schema, n, seed).rows().collect()
}

/// The sweep design of `n` rows over `schema` from the seed's `sweep` stream, row by row:
/// row `i` is computed on its own (same seed, same rows, whatever the chunking or thread
/// count), so `ormp sim sweep --n 100000000` holds one chunk at a time.
pub fn sweep_design(schema: &InputSchema, n: usize, seed: u64) -> DesignStream {
    schema.latin_hypercube_stream(n, &mut Streams::new(seed).domain(domains::SWEEP).stream(0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use ormp_core::schema::Scale;

    #[test]
    fn table_4_2_schema_has_the_corrected_labels_and_log_moduli() {
        let t = table_4_2();
        assert_eq!(t.names(), TABLE_4_2_INPUTS.map(String::from).to_vec());
        let get = |n: &str| t.get(n).expect("input");
        assert_eq!(
            (get("friction_angle").lower, get("friction_angle").upper),
            (22.5, 37.5)
        );
        assert_eq!(
            (get("janosi_k").lower, get("janosi_k").upper),
            (0.001, 0.05)
        );
        assert_eq!(get("cohesion").upper, 1000.0);
        assert_eq!(get("k_c").upper, 1e10);
        assert_eq!(get("slope_deg").unit, "deg");
        let logs: Vec<&str> = t
            .inputs
            .iter()
            .filter(|i| i.scale == Scale::Log10)
            .map(|i| i.name.as_str())
            .collect();
        assert_eq!(logs, ["k_phi", "k_c"]);
        // log-uniform: the midpoint of k_c's design distribution is 1e5.
        assert!((get("k_c").marginal().from_unit(0.5) - 1e5).abs() < 1e-6);
        assert_eq!(get("slope_deg").marginal().from_unit(0.5), 22.5);
        let bad = TABLE_4_2_RON.replace("lower: 1.0, upper: 1e9", "lower: 0.0, upper: 1e9");
        let e = InputSchema::from_ron_str(&bad, Path::new("b.ron")).expect_err("log from zero");
        assert!(e.to_string().contains("k_phi"), "{e}");
    }

    #[test]
    fn the_sweep_design_streams_the_rows_of_sweep_rows() {
        let t = table_4_2();
        let rows = sweep_rows(300, 5);
        assert_eq!(rows, sweep_rows_over(&t, 300, 5));
        let design = sweep_design(&t, 300, 5);
        assert_eq!(design.len(), 300);
        let mut r = [0.0; 7];
        for i in [0, 63, 64, 299] {
            design.row(i, &mut r);
            assert_eq!(&r[..], &rows[i][..], "row {i}");
        }
        assert_eq!(design.chunk(256, 64), rows[256..].concat());
        // Inside the box, one slope per stratum of [0, 45] deg, other seeds other rows.
        assert_eq!(t.outside(&rows.concat()), (0, None));
        let mut strata: Vec<usize> = rows
            .iter()
            .map(|r| (r[0] / 45.0 * 300.0) as usize)
            .collect();
        strata.sort_unstable();
        assert_eq!(strata, (0..300).collect::<Vec<_>>());
        assert_ne!(sweep_rows(300, 6)[0], rows[0]);
    }
}
