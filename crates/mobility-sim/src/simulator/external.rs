//! A [`Simulator`] backed by an external process (PyChrono or any other code) spoken to
//! over stdin/stdout in JSON lines.
//!
//! Protocol, one JSON object per line, UTF-8:
//!
//! * request (to the process): `{"id": N, "x": [x0, x1, ...]}`;
//! * reply (from the process): `{"id": N, "y": [y0, ...]}`, or `{"id": N, "error": "..."}`
//!   when that input cannot be evaluated.
//!
//! Ids are unsigned integers chosen by the adapter; replies may come in any order. Batches
//! are pipelined (all requests written, then the replies collected), so a process that
//! evaluates in parallel can do so. A process that exits, closes stdout, answers with a line
//! that is not such an object, answers an unknown id or with the wrong number of outputs, or
//! does not answer within the timeout is an error naming the command; after a timeout the
//! process is killed and later calls fail at once.

use std::collections::HashMap;
use std::io::{BufRead, BufReader, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::Mutex;
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::{Simulator, batch_rows};
use crate::error::{Result, SimError};

/// How to start and talk to an external simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalOptions {
    /// Program to run (looked up on `PATH` if not a path).
    pub program: String,
    /// Its arguments.
    pub args: Vec<String>,
    /// Length of an input vector.
    pub n_inputs: usize,
    /// Length of an output vector.
    pub n_outputs: usize,
    /// Longest wait for any one reply.
    pub timeout: Duration,
    /// Input names for reports (`x0, x1, ...` when empty).
    pub input_names: Vec<String>,
    /// Output names for reports (`y0, ...` when empty).
    pub output_names: Vec<String>,
}

impl ExternalOptions {
    /// Options for `program args...` with `n_inputs` inputs, `n_outputs` outputs and a 60 s
    /// timeout.
    pub fn new(
        program: impl Into<String>,
        args: &[&str],
        n_inputs: usize,
        n_outputs: usize,
    ) -> Self {
        ExternalOptions {
            program: program.into(),
            args: args.iter().map(|s| s.to_string()).collect(),
            n_inputs,
            n_outputs,
            timeout: Duration::from_secs(60),
            input_names: Vec::new(),
            output_names: Vec::new(),
        }
    }

    /// The same options with another timeout.
    pub fn with_timeout(mut self, timeout: Duration) -> Self {
        self.timeout = timeout;
        self
    }
}

/// A request line.
#[derive(Debug, Serialize)]
struct Request<'a> {
    id: u64,
    x: &'a [f64],
}

/// A reply line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Reply {
    id: u64,
    #[serde(default)]
    y: Option<Vec<f64>>,
    #[serde(default)]
    error: Option<String>,
}

/// What the reader thread hands over.
enum Line {
    Text(String),
    Closed,
}

struct Process {
    child: Child,
    stdin: Option<ChildStdin>,
    lines: Receiver<Line>,
    next_id: u64,
    /// Why the process can no longer be used, once it cannot.
    broken: Option<String>,
}

/// An external simulator process (see the module docs for the protocol).
pub struct ExternalSimulator {
    opts: ExternalOptions,
    command: String,
    process: Mutex<Process>,
}

impl std::fmt::Debug for ExternalSimulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalSimulator")
            .field("command", &self.command)
            .finish()
    }
}

impl ExternalSimulator {
    /// Starts the process.
    pub fn spawn(opts: ExternalOptions) -> Result<Self> {
        let command = std::iter::once(opts.program.as_str())
            .chain(opts.args.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(" ");
        let mut child = Command::new(&opts.program)
            .args(&opts.args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|source| SimError::ExternalSpawn {
                command: command.clone(),
                source,
            })?;
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().ok_or_else(|| SimError::ExternalSpawn {
            command: command.clone(),
            source: std::io::Error::other("no stdout pipe"),
        })?;
        let (tx, rx) = mpsc::channel();
        // The reader thread ends when the process closes stdout (or the adapter is dropped).
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            let mut buf = String::new();
            loop {
                buf.clear();
                match reader.read_line(&mut buf) {
                    Ok(0) | Err(_) => {
                        let _ = tx.send(Line::Closed);
                        return;
                    }
                    Ok(_) => {
                        if tx.send(Line::Text(buf.trim_end().to_string())).is_err() {
                            return;
                        }
                    }
                }
            }
        });
        let process = Process {
            child,
            stdin,
            lines: rx,
            next_id: 0,
            broken: None,
        };
        Ok(ExternalSimulator {
            opts,
            command,
            process: Mutex::new(process),
        })
    }

    /// The command line.
    pub fn command(&self) -> &str {
        &self.command
    }

    /// Sends `xs` and collects the replies in input order.
    fn request(&self, xs: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
        for x in xs {
            if x.len() != self.opts.n_inputs {
                return Err(SimError::InputLength {
                    what: format!("external simulator `{}`", self.command),
                    expected: self.opts.n_inputs,
                    got: x.len(),
                });
            }
            if let Some(k) = x.iter().position(|v| !v.is_finite()) {
                return Err(SimError::InvalidInput {
                    index: k,
                    name: self
                        .opts
                        .input_names
                        .get(k)
                        .cloned()
                        .unwrap_or_else(|| format!("x{k}")),
                    value: x[k],
                    reason: "must be finite to be sent as JSON".into(),
                });
            }
        }
        let mut guard = self
            .process
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        let proc = &mut *guard;
        if let Some(why) = &proc.broken {
            return Err(SimError::ExternalDied {
                command: self.command.clone(),
                id: proc.next_id,
                status: why.clone(),
            });
        }
        let first = proc.next_id;
        proc.next_id += xs.len() as u64;
        // Write every request first (pipelining).
        let mut text = String::new();
        for (k, x) in xs.iter().enumerate() {
            let line = serde_json::to_string(&Request {
                id: first + k as u64,
                x,
            })
            .map_err(|e| SimError::numerical("JSON encoding", e.to_string()))?;
            text.push_str(&line);
            text.push('\n');
        }
        let write = proc
            .stdin
            .as_mut()
            .map(|s| s.write_all(text.as_bytes()).and_then(|_| s.flush()));
        if !matches!(write, Some(Ok(()))) {
            let status = exit_status(&mut proc.child);
            proc.broken = Some(status.clone());
            return Err(SimError::ExternalDied {
                command: self.command.clone(),
                id: first,
                status,
            });
        }
        // Collect replies by id.
        let mut got: HashMap<u64, Vec<f64>> = HashMap::with_capacity(xs.len());
        let deadline_each = self.opts.timeout;
        while got.len() < xs.len() {
            let pending = (first..first + xs.len() as u64)
                .find(|id| !got.contains_key(id))
                .unwrap_or(first);
            let started = Instant::now();
            let line = match proc.lines.recv_timeout(deadline_each) {
                Ok(Line::Text(t)) => t,
                Ok(Line::Closed) | Err(RecvTimeoutError::Disconnected) => {
                    let status = wait_status(&mut proc.child);
                    proc.broken = Some(status.clone());
                    return Err(SimError::ExternalDied {
                        command: self.command.clone(),
                        id: pending,
                        status,
                    });
                }
                Err(RecvTimeoutError::Timeout) => {
                    let _ = proc.child.kill();
                    let _ = proc.child.wait();
                    proc.broken = Some(format!(
                        "killed after a {:.3} s timeout",
                        deadline_each.as_secs_f64()
                    ));
                    return Err(SimError::ExternalTimeout {
                        command: self.command.clone(),
                        id: pending,
                        timeout_s: started
                            .elapsed()
                            .as_secs_f64()
                            .max(deadline_each.as_secs_f64()),
                    });
                }
            };
            if line.trim().is_empty() {
                continue;
            }
            let bad = |reason: String| SimError::ExternalProtocol {
                command: self.command.clone(),
                line: line.chars().take(200).collect(),
                reason,
            };
            let reply: Reply =
                serde_json::from_str(&line).map_err(|e| bad(format!("not a reply object: {e}")))?;
            if reply.id < first
                || reply.id >= first + xs.len() as u64
                || got.contains_key(&reply.id)
            {
                return Err(bad(format!(
                    "unexpected id {} (pending {first}..{})",
                    reply.id,
                    first + xs.len() as u64
                )));
            }
            match (reply.y, reply.error) {
                (_, Some(message)) => {
                    return Err(SimError::ExternalReported {
                        command: self.command.clone(),
                        id: reply.id,
                        message,
                    });
                }
                (Some(y), None) => {
                    if y.len() != self.opts.n_outputs {
                        return Err(bad(format!(
                            "{} outputs, expected {}",
                            y.len(),
                            self.opts.n_outputs
                        )));
                    }
                    got.insert(reply.id, y);
                }
                (None, None) => return Err(bad("neither `y` nor `error`".into())),
            }
        }
        Ok((first..first + xs.len() as u64)
            .map(|id| got.remove(&id).unwrap_or_default())
            .collect())
    }
}

/// The exit status if the child has exited, else a note that it still runs.
fn exit_status(child: &mut Child) -> String {
    match child.try_wait() {
        Ok(Some(s)) => s.to_string(),
        Ok(None) => "still running, stdin closed".into(),
        Err(e) => format!("status unknown: {e}"),
    }
}

/// Waits briefly for the child to exit after it closed stdout.
fn wait_status(child: &mut Child) -> String {
    for _ in 0..50 {
        if let Ok(Some(s)) = child.try_wait() {
            return s.to_string();
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    "still running, stdout closed".into()
}

impl Drop for ExternalSimulator {
    fn drop(&mut self) {
        let proc = self
            .process
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        // Closing stdin asks a well-behaved process to finish; then make sure it does.
        proc.stdin.take();
        if !matches!(proc.child.try_wait(), Ok(Some(_))) {
            std::thread::sleep(Duration::from_millis(20));
            if !matches!(proc.child.try_wait(), Ok(Some(_))) {
                let _ = proc.child.kill();
            }
        }
        let _ = proc.child.wait();
    }
}

impl Simulator for ExternalSimulator {
    fn n_inputs(&self) -> usize {
        self.opts.n_inputs
    }

    fn n_outputs(&self) -> usize {
        self.opts.n_outputs
    }

    fn input_names(&self) -> Vec<String> {
        if self.opts.input_names.len() == self.opts.n_inputs {
            self.opts.input_names.clone()
        } else {
            (0..self.opts.n_inputs).map(|k| format!("x{k}")).collect()
        }
    }

    fn output_names(&self) -> Vec<String> {
        if self.opts.output_names.len() == self.opts.n_outputs {
            self.opts.output_names.clone()
        } else {
            (0..self.opts.n_outputs).map(|k| format!("y{k}")).collect()
        }
    }

    fn eval(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = self.request(&[x])?;
        out.pop()
            .ok_or_else(|| SimError::numerical("external simulator", "no reply"))
    }

    /// One pipelined exchange with the process (the process may evaluate in parallel):
    /// every row of the flat row-major batch `x` is sent before any reply is read.
    fn eval_batch(&self, x: &[f64]) -> Result<Vec<f64>> {
        let d = batch_rows(self, x)?;
        let rows: Vec<&[f64]> = if d == 0 {
            Vec::new()
        } else {
            x.chunks(d).collect()
        };
        Ok(self.request(&rows)?.concat())
    }
}
