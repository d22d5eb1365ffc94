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
//! are pipelined (all requests written by a writer thread while the replies are collected),
//! so a process that evaluates in parallel can do so. Every reply has the same number of
//! outputs: [`ExternalOptions::n_outputs`], or, when that is 0, as many as the first reply.
//!
//! Failures, each an error naming the command:
//!
//! * an `error` reply is [`SimError::ExternalReported`] with the process's own message, the
//!   request id and its input;
//! * a line that is not such an object, an id that was not asked for (or answered twice),
//!   the wrong number of outputs: [`SimError::ExternalProtocol`] with the line;
//! * a process that exits or closes stdout: [`SimError::ExternalDied`] with its exit status
//!   and the last lines of its stderr (which is also passed through to this process's
//!   stderr as it comes);
//! * no reply within [`ExternalOptions::timeout`] (60 s by default) of the request or of
//!   the previous reply: [`SimError::ExternalTimeout`].
//!
//! Only an `error` reply to the last outstanding request of a call leaves the process in
//! use: there is nothing left to read, so the next call starts in step. After any other
//! failure the adapter gives up rather than read replies that belong to the failed call:
//! the process is stopped and every later call fails at once with the same error.

use std::collections::{HashMap, VecDeque};
use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStderr, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::{Simulator, batch_rows};
use crate::error::{Result, SimError};

/// Longest reply line read, in bytes (a longer one is a protocol error, not an allocation
/// without bound).
const MAX_LINE: usize = 16 << 20;
/// Characters of an offending line quoted in an error.
const QUOTE_CHARS: usize = 200;
/// Lines of the process's stderr kept for error messages.
const TAIL_LINES: usize = 5;
/// Characters kept of each of those lines.
const TAIL_CHARS: usize = 300;

/// How to start and talk to an external simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct ExternalOptions {
    /// Program to run (looked up on `PATH` if not a path).
    pub program: String,
    /// Its arguments.
    pub args: Vec<String>,
    /// Length of an input vector.
    pub n_inputs: usize,
    /// Length of an output vector; 0: as many as the first reply has (at least one), and
    /// [`Simulator::n_outputs`] is 0 until that reply.
    pub n_outputs: usize,
    /// Longest wait for any one reply (counted from the request, or from the previous
    /// reply of a batch); the process is killed when it passes.
    pub timeout: Duration,
    /// Input names for reports (`x0, x1, ...` when empty).
    pub input_names: Vec<String>,
    /// Output names for reports (`y0, ...` when empty).
    pub output_names: Vec<String>,
}

impl ExternalOptions {
    /// Options for `program args...` with `n_inputs` inputs, `n_outputs` outputs (0: as
    /// many as the first reply) and a 60 s timeout.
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

/// What the stdout reader thread hands over.
enum Line {
    Text(String),
    /// A line over [`MAX_LINE`] bytes (its start); the reader stops.
    TooLong(String),
    Closed,
}

/// The last lines of the process's stderr.
#[derive(Default)]
struct Tail {
    lines: VecDeque<String>,
    /// The process closed its stderr.
    done: bool,
}

/// Why a call failed, kept to fail every later call the same way once the process is
/// stopped (a [`SimError`] is not `Clone`).
#[derive(Debug, Clone)]
enum Fault {
    Died { id: u64, status: String },
    Timeout { id: u64, timeout_s: f64 },
    Protocol { line: String, reason: String },
    Reported { id: u64, message: String },
}

impl Fault {
    fn to_error(&self, command: &str) -> SimError {
        let command = command.to_string();
        match self.clone() {
            Fault::Died { id, status } => SimError::ExternalDied {
                command,
                id,
                status,
            },
            Fault::Timeout { id, timeout_s } => SimError::ExternalTimeout {
                command,
                id,
                timeout_s,
            },
            Fault::Protocol { line, reason } => SimError::ExternalProtocol {
                command,
                line,
                reason,
            },
            Fault::Reported { id, message } => SimError::ExternalReported {
                command,
                id,
                message,
            },
        }
    }
}

/// A failed exchange: the fault, and whether the process is still in step (nothing of the
/// call left unread).
struct Stop {
    fault: Fault,
    in_step: bool,
}

impl Stop {
    fn fatal(fault: Fault) -> Self {
        Stop {
            fault,
            in_step: false,
        }
    }
}

struct Process {
    child: Child,
    /// To the writer thread, which owns the child's stdin (dropping this closes it).
    requests: Option<Sender<String>>,
    lines: Receiver<Line>,
    stderr: Arc<Mutex<Tail>>,
    next_id: u64,
    /// Why the process was stopped, once it was.
    broken: Option<Fault>,
}

impl Process {
    /// Closes stdin, kills the process and reaps it.
    fn stop(&mut self) {
        self.requests.take();
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }

    /// What became of a process that `closed` a pipe (its stdout, or its stdin for a
    /// request): its exit status, or that it still runs, and the end of its stderr.
    fn gone_status(&mut self, closed: &str) -> String {
        let mut status = None;
        for _ in 0..50 {
            if let Ok(Some(s)) = self.child.try_wait() {
                status = Some(s);
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let mut text = match status {
            Some(s) => format!("exited early, {s}"),
            None => format!("closed its {closed} but is still running"),
        };
        // Let the stderr reader catch up with a process that has just exited.
        for _ in 0..20 {
            if lock(&self.stderr).done {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        let tail = lock(&self.stderr);
        if !tail.lines.is_empty() {
            let lines: Vec<&str> = tail.lines.iter().map(String::as_str).collect();
            text.push_str(&format!("; its stderr ended with: {}", lines.join(" | ")));
        }
        text
    }
}

/// Locks `m`, also after a panic of another holder (the data stay consistent: every
/// update is a single assignment or push).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

/// An external simulator process (see the module docs for the protocol).
pub struct ExternalSimulator {
    opts: ExternalOptions,
    command: String,
    /// Outputs per reply: the configured number, or that of the first reply (0 before it).
    outputs: AtomicUsize,
    process: Mutex<Process>,
}

impl std::fmt::Debug for ExternalSimulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExternalSimulator")
            .field("command", &self.command)
            .finish()
    }
}

/// Starts a named helper thread.
fn thread(
    name: &str,
    command: &str,
    body: impl FnOnce() + Send + 'static,
) -> Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new()
        .name(format!("external-{name}"))
        .spawn(body)
        .map_err(|source| SimError::ExternalSpawn {
            command: command.to_string(),
            source,
        })
}

/// Forwards the reply lines of `stdout` until it closes.
fn read_replies(stdout: ChildStdout, tx: &Sender<Line>) {
    let mut reader = BufReader::new(stdout);
    let mut buf = Vec::new();
    loop {
        buf.clear();
        let line = match (&mut reader)
            .take(MAX_LINE as u64 + 1)
            .read_until(b'\n', &mut buf)
        {
            Ok(0) | Err(_) => Line::Closed,
            Ok(_) if buf.len() > MAX_LINE && buf.last() != Some(&b'\n') => {
                Line::TooLong(String::from_utf8_lossy(&buf[..QUOTE_CHARS]).into_owned())
            }
            Ok(_) => Line::Text(String::from_utf8_lossy(&buf).trim_end().to_string()),
        };
        let last = !matches!(line, Line::Text(_));
        if tx.send(line).is_err() || last {
            return;
        }
    }
}

/// Passes `stderr` through to this process's stderr, keeping its last lines in `tail`.
fn read_stderr(stderr: ChildStderr, tail: &Mutex<Tail>) {
    let mut reader = BufReader::new(stderr);
    let mut buf = Vec::new();
    loop {
        buf.clear();
        match (&mut reader)
            .take(MAX_LINE as u64)
            .read_until(b'\n', &mut buf)
        {
            Ok(0) | Err(_) => break,
            Ok(_) => {
                let _ = std::io::stderr().write_all(&buf);
                let text = String::from_utf8_lossy(&buf);
                let text = text.trim();
                if !text.is_empty() {
                    let mut t = lock(tail);
                    t.lines.push_back(text.chars().take(TAIL_CHARS).collect());
                    if t.lines.len() > TAIL_LINES {
                        t.lines.pop_front();
                    }
                }
            }
        }
    }
    lock(tail).done = true;
}

/// Writes each batch of request lines to `stdin` until the channel closes or a write fails.
fn write_requests(mut stdin: ChildStdin, rx: &Receiver<String>) {
    for text in rx {
        if stdin
            .write_all(text.as_bytes())
            .and_then(|()| stdin.flush())
            .is_err()
        {
            return;
        }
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
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|source| SimError::ExternalSpawn {
                command: command.clone(),
                source,
            })?;
        let pipes = (child.stdin.take(), child.stdout.take(), child.stderr.take());
        let (Some(stdin), Some(stdout), Some(stderr)) = pipes else {
            let _ = child.kill();
            let _ = child.wait();
            return Err(SimError::ExternalSpawn {
                command,
                source: std::io::Error::other("a pipe to the process is missing"),
            });
        };
        let (line_tx, lines) = mpsc::channel();
        let (requests, request_rx) = mpsc::channel::<String>();
        let tail = Arc::new(Mutex::new(Tail::default()));
        let tail_w = Arc::clone(&tail);
        // The threads end when the process closes its pipes (it is killed at the latest
        // when the adapter is dropped).
        let started = thread("stdout", &command, move || read_replies(stdout, &line_tx))
            .and_then(|_| thread("stderr", &command, move || read_stderr(stderr, &tail_w)))
            .and_then(|_| {
                thread("stdin", &command, move || {
                    write_requests(stdin, &request_rx)
                })
            });
        if let Err(e) = started {
            let _ = child.kill();
            let _ = child.wait();
            return Err(e);
        }
        let process = Process {
            child,
            requests: Some(requests),
            lines,
            stderr: tail,
            next_id: 0,
            broken: None,
        };
        Ok(ExternalSimulator {
            outputs: AtomicUsize::new(opts.n_outputs),
            opts,
            command,
            process: Mutex::new(process),
        })
    }

    /// The command line.
    pub fn command(&self) -> &str {
        &self.command
    }

    /// Refuses inputs of the wrong length or that JSON cannot carry.
    fn check_inputs(&self, xs: &[&[f64]]) -> Result<()> {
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
        Ok(())
    }

    /// Sends `xs` and collects the replies in input order.
    fn request(&self, xs: &[&[f64]]) -> Result<Vec<Vec<f64>>> {
        self.check_inputs(xs)?;
        if xs.is_empty() {
            return Ok(Vec::new());
        }
        let mut guard = lock(&self.process);
        let proc = &mut *guard;
        if let Some(fault) = &proc.broken {
            return Err(fault.to_error(&self.command));
        }
        let first = proc.next_id;
        proc.next_id += xs.len() as u64;
        let text = encode(xs, first)?;
        let sent = proc
            .requests
            .as_ref()
            .is_some_and(|tx| tx.send(text).is_ok());
        let result = if sent {
            self.collect(proc, first, xs)
        } else {
            Err(Stop::fatal(Fault::Died {
                id: first,
                status: proc.gone_status("stdin"),
            }))
        };
        result.map_err(|stop| {
            if !stop.in_step {
                proc.stop();
                proc.broken = Some(stop.fault.clone());
            }
            stop.fault.to_error(&self.command)
        })
    }

    /// Reads the replies to requests `first..first + xs.len()`.
    fn collect(
        &self,
        proc: &mut Process,
        first: u64,
        xs: &[&[f64]],
    ) -> std::result::Result<Vec<Vec<f64>>, Stop> {
        let end = first + xs.len() as u64;
        let mut got: HashMap<u64, Vec<f64>> = HashMap::with_capacity(xs.len());
        let timeout = self.opts.timeout;
        // `None`: a timeout too long to represent, i.e. none.
        let mut deadline = Instant::now().checked_add(timeout);
        let pending = |got: &HashMap<u64, Vec<f64>>| {
            (first..end)
                .find(|id| !got.contains_key(id))
                .unwrap_or(first)
        };
        while got.len() < xs.len() {
            let received = match deadline {
                Some(d) => proc
                    .lines
                    .recv_timeout(d.saturating_duration_since(Instant::now())),
                None => proc
                    .lines
                    .recv()
                    .map_err(|_| RecvTimeoutError::Disconnected),
            };
            let line = match received {
                Ok(Line::Text(t)) => t,
                Ok(Line::TooLong(head)) => {
                    return Err(Stop::fatal(Fault::Protocol {
                        line: head,
                        reason: format!("a reply line longer than {MAX_LINE} bytes"),
                    }));
                }
                Ok(Line::Closed) | Err(RecvTimeoutError::Disconnected) => {
                    return Err(Stop::fatal(Fault::Died {
                        id: pending(&got),
                        status: proc.gone_status("stdout"),
                    }));
                }
                Err(RecvTimeoutError::Timeout) => {
                    return Err(Stop::fatal(Fault::Timeout {
                        id: pending(&got),
                        timeout_s: timeout.as_secs_f64(),
                    }));
                }
            };
            if line.trim().is_empty() {
                continue;
            }
            let (id, y) = self.check_reply(&line, first, xs, &got)?;
            got.insert(id, y);
            deadline = Instant::now().checked_add(timeout);
        }
        Ok((first..end)
            .map(|id| got.remove(&id).unwrap_or_default())
            .collect())
    }

    /// The id and outputs of a reply line to one of requests `first..first + xs.len()`
    /// (`got`: those already answered).
    fn check_reply(
        &self,
        line: &str,
        first: u64,
        xs: &[&[f64]],
        got: &HashMap<u64, Vec<f64>>,
    ) -> std::result::Result<(u64, Vec<f64>), Stop> {
        let bad = |reason: String| {
            Stop::fatal(Fault::Protocol {
                line: line.chars().take(QUOTE_CHARS).collect(),
                reason,
            })
        };
        let reply: Reply = serde_json::from_str(line).map_err(|e| bad(not_a_reply(line, &e)))?;
        let end = first + xs.len() as u64;
        let id = reply.id;
        let Some(x) = id
            .checked_sub(first)
            .and_then(|k| usize::try_from(k).ok())
            .and_then(|k| xs.get(k))
        else {
            let waiting = if end - first == 1 {
                format!("request {first}")
            } else {
                format!("requests {first}..={}", end - 1)
            };
            return Err(bad(format!(
                "id {id} was not asked for (waiting for {waiting})"
            )));
        };
        if got.contains_key(&id) {
            return Err(bad(format!("a second reply to request {id}")));
        }
        match (reply.y, reply.error) {
            (_, Some(message)) => Err(Stop {
                fault: Fault::Reported {
                    id,
                    message: format!("{message} (input x = {x:?})"),
                },
                // The last outstanding reply: the process is in step for the next call.
                in_step: got.len() + 1 == xs.len(),
            }),
            (Some(y), None) => {
                self.check_outputs(&y, id, x).map_err(bad)?;
                Ok((id, y))
            }
            (None, None) => Err(bad("neither `y` nor `error`".into())),
        }
    }

    /// Checks the number of outputs of the reply to request `id` (input `x`); the first
    /// reply sets it when it was not configured.
    fn check_outputs(&self, y: &[f64], id: u64, x: &[f64]) -> std::result::Result<(), String> {
        let expected = self.outputs.load(Ordering::Acquire);
        if expected == 0 {
            if y.is_empty() {
                return Err(format!(
                    "the reply to request {id} (input x = {x:?}) has no outputs (`y` must \
                     hold at least one number)"
                ));
            }
            self.outputs.store(y.len(), Ordering::Release);
            return Ok(());
        }
        if y.len() == expected {
            return Ok(());
        }
        let why = if self.opts.n_outputs > 0 {
            "the configured number of outputs"
        } else {
            "as many as the first reply had"
        };
        Err(format!(
            "the reply to request {id} (input x = {x:?}) has {} outputs, expected {expected} \
             ({why})",
            y.len()
        ))
    }
}

/// The request lines of `xs` with ids from `first`.
fn encode(xs: &[&[f64]], first: u64) -> Result<String> {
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
    Ok(text)
}

/// Why `line` is not a reply object, with a hint for the usual mistakes.
fn not_a_reply(line: &str, e: &serde_json::Error) -> String {
    let mut reason = format!("not a reply object ({e})");
    if line.contains("NaN") || line.contains("Infinity") {
        reason.push_str(
            "; NaN and Infinity are not JSON numbers: answer {\"id\": N, \"error\": \"...\"} \
             for an input without a finite result",
        );
    } else if !line.trim_start().starts_with('{') {
        reason.push_str(
            "; a model must print nothing but reply lines on stdout (log to stderr instead)",
        );
    }
    reason
}

impl Drop for ExternalSimulator {
    fn drop(&mut self) {
        let proc = self
            .process
            .get_mut()
            .unwrap_or_else(|poisoned| poisoned.into_inner());
        // Closing stdin asks a well-behaved process to finish; then make sure it does.
        proc.requests.take();
        if !matches!(proc.child.try_wait(), Ok(Some(_))) {
            std::thread::sleep(Duration::from_millis(20));
        }
        proc.stop();
    }
}

impl Simulator for ExternalSimulator {
    fn n_inputs(&self) -> usize {
        self.opts.n_inputs
    }

    /// The configured number of outputs; when that was 0, the number in the first reply
    /// (0 before it).
    fn n_outputs(&self) -> usize {
        self.outputs.load(Ordering::Acquire)
    }

    fn input_names(&self) -> Vec<String> {
        if self.opts.input_names.len() == self.opts.n_inputs {
            self.opts.input_names.clone()
        } else {
            (0..self.opts.n_inputs).map(|k| format!("x{k}")).collect()
        }
    }

    fn output_names(&self) -> Vec<String> {
        let m = self.n_outputs();
        if self.opts.output_names.len() == m {
            self.opts.output_names.clone()
        } else {
            (0..m).map(|k| format!("y{k}")).collect()
        }
    }

    fn eval(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = self.request(&[x])?;
        out.pop()
            .ok_or_else(|| SimError::numerical("external simulator", "no reply"))
    }

    /// One pipelined exchange with the process (the process may evaluate in parallel):
    /// every row of the flat row-major batch `x` is sent before any reply is awaited.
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
