//! The external-simulator adapter against `echo-sim` (a binary of this crate that speaks the
//! JSON-lines protocol with the built-in quasi-static model): correct replies match the
//! built-in simulator bit for bit, and every kind of misbehaviour is a clear error that
//! names its cause; after a failure the adapter never reads replies of the failed call.

use std::time::{Duration, Instant};

use mobility_sim::inputs::sweep_rows;
use mobility_sim::simulator::external::{ExternalOptions, ExternalSimulator};
use mobility_sim::{MaxSpeedSimulator, SimError, Simulator, SpeedMethod, Vehicle};

fn echo(args: &[&str]) -> ExternalSimulator {
    echo_with(args, 1, Duration::from_secs(20))
}

/// `echo-sim args...` with `n_outputs` configured (0: learnt from the first reply).
fn echo_with(args: &[&str], n_outputs: usize, timeout: Duration) -> ExternalSimulator {
    let opts = ExternalOptions::new(env!("CARGO_BIN_EXE_echo-sim"), args, 7, n_outputs)
        .with_timeout(timeout);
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
    assert!(
        e.to_string().contains("no reply to request 0 within 0.3 s"),
        "{e}"
    );
    // Later calls fail at once, with the same error.
    let t0 = Instant::now();
    assert!(matches!(
        ext.eval(&x),
        Err(SimError::ExternalTimeout { id: 0, .. })
    ));
    assert!(t0.elapsed() < Duration::from_millis(200));
}

#[test]
fn wrong_ids_and_output_counts_are_protocol_errors() {
    let x = sweep_rows(1, 1).remove(0);
    let e = echo(&["--mode", "wrong-id"])
        .eval(&x)
        .expect_err("wrong id");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("id 1000 was not asked for (waiting for request 0)")),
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
    let e = echo(&["--mode", "twice"])
        .eval_batch(&sweep_rows(2, 1).concat())
        .expect_err("answers twice");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("a second reply to request 0")),
        "{e:?}"
    );
    let e = echo(&["--mode", "nan"]).eval(&x).expect_err("NaN");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("NaN and Infinity are not JSON")),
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

#[test]
fn error_reply_names_the_model_message_the_request_and_its_input() {
    let ext = echo(&["--mode", "error-once", "--after", "1"]);
    let xs = sweep_rows(3, 2);
    ext.eval(&xs[0]).expect("first is fine");
    let e = ext.eval(&xs[1]).expect_err("refuses the second");
    let text = e.to_string();
    match &e {
        SimError::ExternalReported { id, message, .. } => {
            assert_eq!(*id, 1);
            assert!(message.contains("refusing on purpose"), "{message}");
            assert!(message.contains(&format!("{:?}", xs[1])), "{message}");
        }
        other => panic!("{other:?}"),
    }
    assert!(
        text.contains("echo-sim") && text.contains("request 1"),
        "{text}"
    );
    // An error reply to the only outstanding request leaves the process in step.
    assert_eq!(ext.eval(&xs[2]).expect("serves on").len(), 1);
}

#[test]
fn error_reply_in_a_batch_stops_the_process_and_stale_replies_are_never_read() {
    let ext = echo(&["--mode", "error", "--after", "2"]);
    let xs = sweep_rows(6, 3);
    let e = ext.eval_batch(&xs.concat()).expect_err("request 2 refused");
    assert!(
        matches!(&e, SimError::ExternalReported { id: 2, message, .. }
            if message.contains("refusing on purpose") && message.contains(&format!("{:?}", xs[2]))),
        "{e:?}"
    );
    // Replies 3..5 of that batch are still in the pipe of a process that went on: a
    // retry gets the first error again at once instead of reading them.
    for _ in 0..2 {
        let again = ext.eval(&xs[0]).expect_err("stopped");
        assert!(
            matches!(&again, SimError::ExternalReported { id: 2, .. }),
            "{again:?}"
        );
        assert!(!again.to_string().contains("not asked for"), "{again}");
    }
    assert!(matches!(
        ext.eval_batch(&xs[..2].concat()),
        Err(SimError::ExternalReported { id: 2, .. })
    ));
}

#[test]
fn wrong_output_counts_name_expected_and_got() {
    let xs = sweep_rows(4, 4);
    // Against the configured number.
    let e = echo(&["--mode", "long"])
        .eval(&xs[0])
        .expect_err("2 outputs");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. }
            if reason.contains("has 2 outputs, expected 1 (the configured number of outputs)")),
        "{e:?}"
    );
    // Against the first reply when none was configured.
    let ext = echo_with(
        &["--outputs", "3", "--mode", "long", "--after", "2"],
        0,
        Duration::from_secs(20),
    );
    assert_eq!(ext.n_outputs(), 0);
    let y = ext.eval(&xs[0]).expect("three outputs");
    assert_eq!((y.len(), ext.n_outputs()), (3, 3));
    assert_eq!(ext.output_names(), ["y0", "y1", "y2"]);
    assert_eq!(y[1], y[0] + 1.0);
    let e = ext
        .eval_batch(&xs[1..].concat())
        .expect_err("the third has 4");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. }
            if reason.contains("request 2") && reason.contains("has 4 outputs, expected 3 (as many as the first reply had)")),
        "{e:?}"
    );
    // The process was stopped: the batch's last reply is never read.
    assert!(matches!(
        ext.eval(&xs[0]),
        Err(SimError::ExternalProtocol { .. })
    ));
    // No outputs at all, with nothing configured.
    let e = echo_with(&["--mode", "short"], 0, Duration::from_secs(20))
        .eval(&xs[0])
        .expect_err("empty y");
    assert!(
        matches!(&e, SimError::ExternalProtocol { reason, .. } if reason.contains("has no outputs")),
        "{e:?}"
    );
}

#[test]
fn early_exit_names_the_status_and_the_end_of_stderr() {
    let ext = echo(&["--mode", "die", "--after", "1"]);
    let xs = sweep_rows(4, 5);
    ext.eval(&xs[0]).expect("first is fine");
    let e = ext.eval_batch(&xs[1..].concat()).expect_err("dies");
    match &e {
        SimError::ExternalDied { id, status, .. } => {
            assert_eq!(*id, 1);
            assert!(status.contains("exited early, exit status: 3"), "{status}");
            assert!(
                status.contains(
                    "its stderr ended with: echo-sim: exiting early on purpose at request 1"
                ),
                "{status}"
            );
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        ext.eval(&xs[0]),
        Err(SimError::ExternalDied { id: 1, .. })
    ));
}

#[test]
fn silence_times_out_even_with_blank_lines_or_a_batch_too_big_for_the_pipe() {
    let x = sweep_rows(1, 1).remove(0);
    // Blank lines are no reply: they do not restart the clock.
    let ext = echo_with(&["--mode", "chatter"], 1, Duration::from_millis(300));
    let t0 = Instant::now();
    let e = ext.eval(&x).expect_err("chatters");
    assert!(
        matches!(e, SimError::ExternalTimeout { id: 0, .. }),
        "{e:?}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5));
    // A process that stops reading with ~1 MB of requests unwritten: the timeout still
    // fires (the requests are written by their own thread).
    let ext = echo_with(
        &["--mode", "hang", "--after", "3"],
        1,
        Duration::from_millis(300),
    );
    let rows = sweep_rows(8000, 6).concat();
    let t0 = Instant::now();
    let e = ext.eval_batch(&rows).expect_err("hangs");
    assert!(
        matches!(e, SimError::ExternalTimeout { id: 3, .. }),
        "{e:?}"
    );
    assert!(t0.elapsed() < Duration::from_secs(5));
    // The default is generous.
    let opts = ExternalOptions::new("model", &[], 2, 1);
    assert_eq!(opts.timeout, Duration::from_secs(60));
}
