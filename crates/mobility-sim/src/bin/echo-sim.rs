//! `echo-sim`: a reference external simulator for the JSON-lines protocol of
//! `mobility_sim::simulator::external`, answering with the built-in quasi-static HMMWV model
//! (Table 4.2 inputs -> maximum speed). It exists to test the adapter and as a template for
//! wrapping other codes.
//!
//! Usage: `echo-sim [--mode MODE] [--after N] [--outputs M]`
//!
//! `--outputs M` (default 1) answers with `M` outputs `[v, v + 1, ..., v + M - 1]`, `v` the
//! speed. With a misbehaving mode, the first `N` requests (default 0) are answered
//! correctly and the next ones trigger the fault:
//!
//! * `garbage`: a line that is not JSON; `nan`: `{"id":..,"y":[NaN]}` (not JSON either);
//! * `die`: a line on stderr, then exit with status 3 without answering;
//! * `hang`: stop answering (and reading); `chatter`: blank lines on stdout, forever, and
//!   never an answer;
//! * `error`: `{"id":..,"error":"refusing on purpose"}` for every later request;
//!   `error-once`: that for request `N` only;
//! * `wrong-id`: an id that was never sent; `twice`: the same reply two times;
//! * `short`: no outputs; `long`: one output more than `--outputs`.

use std::io::{BufRead, Write};

use mobility_sim::{MaxSpeedSimulator, Simulator, SpeedMethod, Vehicle};

fn main() {
    let mut mode = String::from("ok");
    let mut after = 0usize;
    let mut outputs = 1usize;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--mode" => mode = args.next().unwrap_or_default(),
            "--after" => after = args.next().and_then(|s| s.parse().ok()).unwrap_or(0),
            "--outputs" => outputs = args.next().and_then(|s| s.parse().ok()).unwrap_or(1),
            other => {
                eprintln!("echo-sim: unknown argument {other:?}");
                std::process::exit(2);
            }
        }
    }
    let sim =
        match Vehicle::hmmwv().and_then(|v| MaxSpeedSimulator::new(v, SpeedMethod::QuasiStatic)) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("echo-sim: {e}");
                std::process::exit(1);
            }
        };
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for (served, line) in stdin.lock().lines().enumerate() {
        let Ok(line) = line else { return };
        if line.trim().is_empty() {
            continue;
        }
        let req: serde_json::Value = match serde_json::from_str(&line) {
            Ok(v) => v,
            Err(e) => {
                eprintln!("echo-sim: bad request: {e}");
                continue;
            }
        };
        let id = req.get("id").and_then(|v| v.as_u64()).unwrap_or(0);
        let x: Vec<f64> = req
            .get("x")
            .and_then(|v| v.as_array())
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default();
        let faulty = match mode.as_str() {
            "ok" => false,
            "error-once" => served == after,
            _ => served >= after,
        };
        let speed = |extra: usize| match sim.eval(&x) {
            Ok(y) => {
                let v = y.first().copied().unwrap_or(0.0);
                let y: Vec<f64> = (0..outputs + extra).map(|k| v + k as f64).collect();
                serde_json::json!({"id": id, "y": y}).to_string()
            }
            Err(e) => serde_json::json!({"id": id, "error": e.to_string()}).to_string(),
        };
        let reply = if faulty {
            match mode.as_str() {
                "garbage" => "this is not JSON {".to_string(),
                "nan" => format!("{{\"id\": {id}, \"y\": [NaN]}}"),
                "die" => {
                    eprintln!("echo-sim: exiting early on purpose at request {id}");
                    std::process::exit(3)
                }
                "hang" => loop {
                    std::thread::sleep(std::time::Duration::from_secs(3600));
                },
                "chatter" => loop {
                    if writeln!(out).and_then(|_| out.flush()).is_err() {
                        return;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(20));
                },
                "error" | "error-once" => {
                    serde_json::json!({"id": id, "error": "refusing on purpose"}).to_string()
                }
                "wrong-id" => serde_json::json!({"id": id + 1000, "y": [0.0]}).to_string(),
                "twice" => {
                    let r = speed(0);
                    format!("{r}\n{r}")
                }
                "short" => serde_json::json!({"id": id, "y": []}).to_string(),
                "long" => speed(1),
                other => {
                    eprintln!("echo-sim: unknown mode {other:?}");
                    std::process::exit(2);
                }
            }
        } else {
            speed(0)
        };
        if writeln!(out, "{reply}").and_then(|_| out.flush()).is_err() {
            return;
        }
    }
}
