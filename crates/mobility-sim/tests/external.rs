//! The external-simulator adapter against `echo-sim` (a binary of this crate that speaks the
//! JSON-lines protocol with the built-in quasi-static model): correct replies match the
//! built-in simulator bit for bit, and every kind of misbehaviour is a clear error.

use std::time::{Duration, Instant};

use mobility_sim::inputs::sweep_rows;
use mobility_sim::simulator::external::{ExternalOptions, ExternalSimulator};
use mobility_sim::{MaxSpeedSimulator, SimError, Simulator, SpeedMethod, Vehicle};

fn echo(args: &[&str]) -> ExternalSimulator {
    let opts = ExternalOptions::new(env!("CARGO_BIN_EXE_echo-sim"), args, 7, 1)
        .with_timeout(Duration::from_secs(20));
    ExternalSimulator::spawn(opts).expect("spawn echo-sim")
}

#[test]
fn replies_match_the_built_in_model() {
    let ext = echo(&[]);
    let local =
        MaxSpeedSimulator::new(Vehicle::hmmwv().expect("fixture"), SpeedMethod::QuasiStatic)
            .expect("sim");
    let xs = sweep_rows(40, 3);
    let flat = xs.concat();
    let remote = ext.eval_batch(&flat).expect("batch");
    let here = local.eval_batch(&flat).expect("local batch");
    assert_eq!(remote.len(), 40);
    assert_eq!(remote, here);
    // Single evaluations continue the same session.
    assert_eq!(ext.eval(&xs[0]).expect("single"), vec![here[0]]);
    assert_eq!((ext.n_inputs(), ext.n_outputs()), (7, 1));
    // A domain error inside the simulator comes back as a reported error, and the process
    // keeps serving.
    let e = ext
        .eval(&[10.0, 1e6, 1e6, 1.0, 100.0, 95.0, 0.01])
        .expect_err("phi 95");
    assert!(
        matches!(e, SimError::ExternalReported { .. }) && e.to_string().contains("friction_angle"),
        "{e}"
    );
    assert_eq!(ext.eval(&xs[1]).expect("still alive"), vec![here[1]]);
    // A ragged batch is refused before anything is sent; the session goes on.
    assert!(matches!(
        ext.eval_batch(&flat[..9]),
        Err(SimError::InputLength {
            expected: 7,
            got: 2,
            ..
        })
    ));
    assert_eq!(ext.eval_batch(&flat[7..21]).expect("two rows"), here[1..3]);
}

#[test]
fn garbled_line_is_a_protocol_error() {
    let ext = echo(&["--mode", "garbage", "--after", "2"]);
    let xs = sweep_rows(3, 1);
    ext.eval(&xs[0]).expect("first is fine");
    ext.eval(&xs[1]).expect("second is fine");
    let e = ext.eval(&xs[2]).expect_err("garbage");
    match &e {
        SimError::ExternalProtocol { line, .. } => assert!(line.contains("not JSON"), "{line}"),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("echo-sim"), "{e}");
}

#[test]
fn dead_process_is_an_error_naming_the_command_and_status() {
    let ext = echo(&["--mode", "die"]);
    let x = sweep_rows(1, 1).remove(0);
    let e = ext.eval(&x).expect_err("dies");
    match &e {
        SimError::ExternalDied { status, id, .. } => {
            assert_eq!(*id, 0);
            assert!(status.contains('3'), "{status}");
        }
        other => panic!("{other:?}"),
    }
    // Later calls fail at once.
    assert!(matches!(ext.eval(&x), Err(SimError::ExternalDied { .. })));
}

#[test]
fn hung_process_times_out_and_is_killed() {
    let opts = ExternalOptions::new(env!("CARGO_BIN_EXE_echo-sim"), &["--mode", "hang"], 7, 1)
        .with_timeout(Duration::from_millis(300));
    let ext = ExternalSimulator::spawn(opts).expect("spawn");
    let x = sweep_rows(1, 1).remove(0);
    let t0 = Instant::now();
    let e = ext.eval(&x).expect_err("hangs");
    assert!(
        matches!(e, SimError::ExternalTimeout { id: 0, .. }),
        "{e:?}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10));
    assert!(matches!(ext.eval(&x), Err(SimError::ExternalDied { .. })));
}

#[test]
fn wrong_ids_and_output_counts_are_protocol_errors() {
    let x = sweep_rows(1, 1).remove(0);
    let e = echo(&["--mode", "wrong-id"])
        .eval(&x)
        .expect_err("wrong id");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("unexpected id")),
        "{e:?}"
    );
    let e = echo(&["--mode", "short"]).eval(&x).expect_err("no outputs");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("outputs")),
        "{e:?}"
    );
    let e = echo(&["--mode", "error"]).eval(&x).expect_err("refuses");
    assert!(
        matches!(&e, SimError::ExternalReported { message, .. } if message.contains("on purpose")),
        "{e:?}"
    );
}

#[test]
fn bad_inputs_and_missing_programs() {
    let ext = echo(&[]);
    assert!(matches!(
        ext.eval(&[1.0, 2.0]),
        Err(SimError::InputLength {
            expected: 7,
            got: 2,
            ..
        })
    ));
    let e = ext
        .eval(&[f64::NAN, 1.0, 1.0, 1.0, 1.0, 30.0, 0.01])
        .expect_err("NaN");
    assert!(
        matches!(e, SimError::InvalidInput { index: 0, .. }),
        "{e:?}"
    );
    let e = ExternalSimulator::spawn(ExternalOptions::new("/nonexistent/simulator", &[], 7, 1))
        .expect_err("missing");
    assert!(
        matches!(e, SimError::ExternalSpawn { .. })
            && e.to_string().contains("/nonexistent/simulator"),
        "{e}"
    );
}
