//! MMR for a path-dependent response (Eqs. 5.28-5.29) against a direct recursion over the
//! same realizations.

use reliability::ReliabilityError;
use reliability::mmr::{PathMmrA, PathPoint, PathResponse};
use terrain_field::tables::builtin::table_3_1;

/// `a_k = phi a_{k-1} + g (cohesion_k - 5)`: a first-order recursion (the shape of a NARX
/// model with one output lag), state `a_{k-1}`.
struct Ar1 {
    phi: f64,
    gain: f64,
}

impl PathResponse for Ar1 {
    type State = f64;
    fn dim(&self) -> usize {
        4
    }
    fn start(&self) -> f64 {
        0.0
    }
    fn step(&self, state: &mut f64, x: &[f64]) -> Result<f64, ReliabilityError> {
        *state = self.phi * *state + self.gain * (x[1] - 5.0);
        Ok(*state)
    }
}

/// Soil ID 3 (cohesion 5 / 0.4, lengths 41 cells), points 2 cells apart, slope ID 4.
fn path(n: usize) -> Vec<PathPoint> {
    (0..n)
        .map(|k| PathPoint {
            x: 2.0 * k as f64,
            y: 0.0,
            slope_id: Some(4),
            soil_id: 3,
        })
        .collect()
}

#[test]
fn mmr_a_is_the_direct_recursion_and_extends_exactly() {
    let table = table_3_1();
    let model = Ar1 {
        phi: 0.8,
        gain: 1.0,
    };
    let (n, pts, th) = (4000, path(60), 1.5);
    let mut m = PathMmrA::new(&table, th, n, 3, model.start()).expect("mmr_a");
    m.extend(&model, &pts).expect("extend");
    // The recursion by hand on the same realizations.
    let mut failures = 0usize;
    let mut firsts = Vec::with_capacity(n);
    for s in 0..n {
        let mut a = 0.0;
        let mut first = None;
        for k in 0..pts.len() {
            let x = m.fields().row(s, k);
            a = 0.8 * a + (x[1] - 5.0);
            if a > th && first.is_none() {
                first = Some(k);
            }
        }
        failures += usize::from(first.is_some());
        firsts.push(first);
    }
    let e = m.estimate();
    assert_eq!(e.failure.pf, failures as f64 / n as f64);
    assert!(m.first_failures().eq(firsts.into_iter()));
    // A mid-range MMR (the test can fail), below every per-point reliability.
    assert!(e.mmr > 0.2 && e.mmr < 0.9, "{}", e.mmr);
    assert!(e.mmr <= e.smr_min);
    // Segment by segment = at once, states included.
    let mut parts = PathMmrA::new(&table, th, n, 3, model.start()).expect("mmr_a");
    for seg in [&pts[..25], &pts[25..26], &pts[26..]] {
        parts.extend(&model, seg).expect("part");
    }
    assert_eq!(parts.estimate(), e);
    assert_eq!(parts.states(), m.states());
}

#[test]
fn a_wrong_model_width_is_refused() {
    struct One;
    impl PathResponse for One {
        type State = ();
        fn dim(&self) -> usize {
            1
        }
        fn start(&self) {}
        fn step(&self, _: &mut (), _: &[f64]) -> Result<f64, ReliabilityError> {
            Ok(0.0)
        }
    }
    let mut m = PathMmrA::new(&table_3_1(), 1.0, 10, 1, ()).expect("mmr_a");
    let err = m.extend(&One, &path(3)).expect_err("refused");
    assert!(err.to_string().contains("response model inputs"), "{err}");
    assert_eq!(m.estimate().points, 0, "the path is unchanged");
}
