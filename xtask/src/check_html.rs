//! `cargo xtask check-html REPORT.html [--screenshot OUT.png]`: opens an HTML report (see
//! `ormp_viz::html`) in headless Chromium, checks that every image loaded, and that a
//! screenshot of the page is a PNG of the window's size that is not blank.
//!
//! Two Chromium runs, each with a fresh profile and the flags that keep it off the network
//! (this machine's network is closed; without them Chromium waits on connections):
//!
//! 1. `--dump-dom`: the DOM once the `load` event has run (both runs have a 5 s
//!    virtual-time budget, so Chromium waits for the page rather than for the clock), in
//!    which the report's script has set `data-images-loaded` and `data-images-total` on
//!    `<body>`. They must be equal and positive.
//! 2. `--screenshot` of a [`WINDOW`] window. The PNG must decode, have that size, and not be
//!    blank: at least [`MIN_NON_BACKGROUND`] of its pixels must differ from its most common
//!    colour (the page background), and it must hold at least [`MIN_DISTINCT_COLORS`]
//!    distinct colours (text, tables and figures, not one flat fill).
//!
//! Each run is killed after [`DEFAULT_TIMEOUT`]. With no Chromium the check is skipped
//! ([`SKIP_MESSAGE`]), not failed.

use std::collections::HashMap;
use std::ffi::{OsStr, OsString};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};

/// What is printed, and returned as [`Outcome::Skipped`], when no Chromium is found.
pub const SKIP_MESSAGE: &str =
    "skipped: no Chromium found (install Debian's `chromium` package, or set ORMP_CHROMIUM)";

/// The environment variable naming the Chromium to use (a path, or a program on `PATH`).
pub const CHROMIUM_ENV: &str = "ORMP_CHROMIUM";

/// The window of the screenshot, `(width, height)` in pixels.
pub const WINDOW: (u32, u32) = (1280, 2400);

/// How long one Chromium run may take before it is killed.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(60);

/// The least fraction of a screenshot's pixels that must differ from its most common colour.
pub const MIN_NON_BACKGROUND: f64 = 0.01;

/// The least number of distinct colours in a screenshot that is not blank.
pub const MIN_DISTINCT_COLORS: usize = 64;

/// The Chromium flags of both runs, before the profile directory and the run's own flags.
const BASE_FLAGS: [&str; 9] = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--virtual-time-budget=5000",
];

/// The result of [`run`]: skipped for want of a browser, or checked.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// No Chromium was found; the message says how to get one.
    Skipped(String),
    /// Every check passed.
    Checked(CheckReport),
}

/// What a passed check saw.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// The Chromium that ran.
    pub chromium: PathBuf,
    /// Images of the page that loaded (`complete && naturalWidth > 0`).
    pub images_loaded: usize,
    /// Images of the page.
    pub images_total: usize,
    /// The screenshot, when one was asked for (otherwise it was taken in a temporary
    /// directory and removed).
    pub screenshot: Option<PathBuf>,
    /// What the screenshot holds.
    pub shot: ScreenshotStats,
}

/// Pixel statistics of a screenshot.
#[derive(Debug, Clone, PartialEq)]
pub struct ScreenshotStats {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Distinct RGB colours (alpha ignored).
    pub distinct_colors: usize,
    /// The most common colour, taken as the page background.
    pub background: [u8; 3],
    /// The fraction of pixels whose colour is not `background`.
    pub non_background: f64,
}

impl std::fmt::Display for CheckReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = &self.shot;
        write!(
            f,
            "ok: {}/{} images loaded; screenshot {} x {} px, {:.1} % of pixels off the \
             background #{:02x}{:02x}{:02x}, {} distinct colours",
            self.images_loaded,
            self.images_total,
            s.width,
            s.height,
            100.0 * s.non_background,
            s.background[0],
            s.background[1],
            s.background[2],
            s.distinct_colors
        )?;
        if let Some(p) = &self.screenshot {
            write!(f, " ({})", p.display())?;
        }
        write!(f, " [{}]", self.chromium.display())
    }
}

/// Checks `report` with the Chromium of [`find_chromium`] (see the module doc), keeping the
/// screenshot at `screenshot` when given; [`Outcome::Skipped`] when there is no Chromium.
pub fn run(report: &Path, screenshot: Option<&Path>) -> anyhow::Result<Outcome> {
    let Some(chromium) = find_chromium()? else {
        return Ok(Outcome::Skipped(SKIP_MESSAGE.into()));
    };
    check_with(&chromium, report, screenshot, DEFAULT_TIMEOUT).map(Outcome::Checked)
}

/// The Chromium to use: `$ORMP_CHROMIUM` when set (an error when it names nothing
/// runnable), else `/usr/bin/chromium`, else the first of `chromium`, `chromium-browser`,
/// `google-chrome` on `PATH`; `None` when there is none.
pub fn find_chromium() -> anyhow::Result<Option<PathBuf>> {
    find_chromium_in(
        std::env::var_os(CHROMIUM_ENV),
        Path::new("/usr/bin/chromium"),
        std::env::var_os("PATH"),
    )
}

/// [`find_chromium`] with its inputs given: the value of `ORMP_CHROMIUM`, the fixed path
/// tried first, and the value of `PATH`.
pub fn find_chromium_in(
    env_value: Option<OsString>,
    fixed: &Path,
    path_var: Option<OsString>,
) -> anyhow::Result<Option<PathBuf>> {
    let on_path = |name: &OsStr| {
        path_var
            .as_deref()
            .into_iter()
            .flat_map(std::env::split_paths)
            .map(|dir| dir.join(name))
            .find(|p| is_executable(p))
    };
    if let Some(value) = env_value.filter(|v| !v.is_empty()) {
        let given = PathBuf::from(&value);
        if given.components().count() > 1 {
            if is_executable(&given) {
                return Ok(Some(given));
            }
        } else if let Some(found) = on_path(&value) {
            return Ok(Some(found));
        }
        bail!(
            "{CHROMIUM_ENV}={} is not an executable file (nor a program on PATH)",
            given.display()
        );
    }
    if is_executable(fixed) {
        return Ok(Some(fixed.to_path_buf()));
    }
    Ok(["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .find_map(|name| on_path(OsStr::new(name))))
}

/// Whether `path` is a file this user may run.
fn is_executable(path: &Path) -> bool {
    let Ok(meta) = std::fs::metadata(path) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        meta.is_file() && meta.permissions().mode() & 0o111 != 0
    }
    #[cfg(not(unix))]
    {
        meta.is_file()
    }
}

/// Checks `report` with `chromium` (see the module doc); each Chromium run is killed after
/// `timeout`. The screenshot is kept at `screenshot` when given.
pub fn check_with(
    chromium: &Path,
    report: &Path,
    screenshot: Option<&Path>,
    timeout: Duration,
) -> anyhow::Result<CheckReport> {
    let report = report
        .canonicalize()
        .with_context(|| format!("cannot open the report {}", report.display()))?;
    let url = file_url(&report);
    let work = tempfile::tempdir().context("cannot create a temporary directory")?;

    let dom_file = work.path().join("dom.html");
    run_chromium(
        chromium,
        &["--dump-dom".into(), url.clone()],
        &dom_file,
        timeout,
    )
    .context("the DOM dump failed")?;
    let dom = std::fs::read_to_string(&dom_file).context("cannot read the dumped DOM")?;
    let (images_loaded, images_total) = images_loaded(&dom)?;
    if images_total == 0 {
        bail!(
            "{} has no images (data-images-total is 0)",
            report.display()
        );
    }
    if images_loaded != images_total {
        bail!(
            "only {images_loaded} of the {images_total} images of {} loaded (a broken or \
             missing figure)",
            report.display()
        );
    }

    let shot_path = match screenshot {
        Some(p) if p.is_absolute() => p.to_path_buf(),
        Some(p) => std::env::current_dir()
            .context("cannot read the current directory")?
            .join(p),
        None => work.path().join("screenshot.png"),
    };
    // A stale file from an earlier run must not pass for this run's screenshot.
    if shot_path.exists() {
        std::fs::remove_file(&shot_path)
            .with_context(|| format!("cannot replace {}", shot_path.display()))?;
    }
    let args = [
        format!("--screenshot={}", shot_path.display()),
        format!("--window-size={},{}", WINDOW.0, WINDOW.1),
        "--hide-scrollbars".into(),
        url,
    ];
    run_chromium(chromium, &args, &work.path().join("shot.out"), timeout)
        .context("the screenshot failed")?;
    let bytes = std::fs::read(&shot_path)
        .with_context(|| format!("Chromium wrote no screenshot at {}", shot_path.display()))?;
    let shot = screenshot_stats(&bytes)?;
    check_screenshot(&shot, WINDOW)?;
    Ok(CheckReport {
        chromium: chromium.to_path_buf(),
        images_loaded,
        images_total,
        screenshot: screenshot.map(|_| shot_path),
        shot,
    })
}

/// Runs `chromium` with [`BASE_FLAGS`], a fresh profile and `args`, its standard output to
/// `stdout`; an error when it fails or outlives `timeout` (then it is killed, with the
/// processes it started).
fn run_chromium(
    chromium: &Path,
    args: &[String],
    stdout: &Path,
    timeout: Duration,
) -> anyhow::Result<()> {
    let profile = tempfile::tempdir().context("cannot create a Chromium profile directory")?;
    let err_path = stdout.with_extension("stderr");
    let out = std::fs::File::create(stdout)
        .with_context(|| format!("cannot create {}", stdout.display()))?;
    let err = std::fs::File::create(&err_path)
        .with_context(|| format!("cannot create {}", err_path.display()))?;
    let mut cmd = Command::new(chromium);
    cmd.args(BASE_FLAGS)
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(args)
        .stdin(Stdio::null())
        .stdout(out)
        .stderr(err);
    // Its own process group, so a timeout can end the renderer and helper processes too.
    #[cfg(unix)]
    std::os::unix::process::CommandExt::process_group(&mut cmd, 0);
    let mut child = cmd
        .spawn()
        .with_context(|| format!("cannot start {}", chromium.display()))?;
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().context("cannot wait for Chromium")? {
            break status;
        }
        if start.elapsed() >= timeout {
            kill_group(&mut child);
            bail!(
                "Chromium did not finish within {} s and was killed{}",
                timeout.as_secs_f64(),
                stderr_tail(&err_path)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    if !status.success() {
        bail!("Chromium exited with {status}{}", stderr_tail(&err_path));
    }
    Ok(())
}

/// Kills `child` and its process group (best effort), then reaps it.
fn kill_group(child: &mut std::process::Child) {
    #[cfg(unix)]
    {
        // The group id is the child's pid (`process_group(0)`); `kill` reaches the whole
        // group without unsafe code.
        let _ = Command::new("kill")
            .args(["-KILL", "--", &format!("-{}", child.id())])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
    let _ = child.kill();
    let _ = child.wait();
}

/// The last lines of Chromium's standard error, for an error message (empty when none).
fn stderr_tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    if lines.is_empty() {
        return String::new();
    }
    let tail = &lines[lines.len().saturating_sub(8)..];
    format!("; its last output:\n  {}", tail.join("\n  "))
}

/// `(data-images-loaded, data-images-total)` of the `<body>` of the dumped `dom`; an error
/// when the page has no body or the report's load script did not set them.
pub fn images_loaded(dom: &str) -> anyhow::Result<(usize, usize)> {
    let Some(start) = dom.find("<body") else {
        bail!("the dumped DOM has no <body> (did Chromium load the page?)");
    };
    let tag = &dom[start..];
    let tag = &tag[..tag.find('>').unwrap_or(tag.len())];
    let attr = |name: &str| -> anyhow::Result<usize> {
        let key = format!("{name}=\"");
        let Some(at) = tag.find(&key) else {
            bail!(
                "<body> has no {name}: the report's load script did not run (not an \
                 ormp-viz report, or the page never finished loading)"
            );
        };
        let value = &tag[at + key.len()..];
        let value = &value[..value.find('"').unwrap_or(value.len())];
        value
            .parse()
            .with_context(|| format!("{name}=\"{value}\" is not a count"))
    };
    Ok((attr("data-images-loaded")?, attr("data-images-total")?))
}

/// Decodes the PNG `bytes` and counts its colours (alpha ignored).
pub fn screenshot_stats(bytes: &[u8]) -> anyhow::Result<ScreenshotStats> {
    let mut decoder = png::Decoder::new(bytes);
    decoder.set_transformations(png::Transformations::EXPAND | png::Transformations::STRIP_16);
    let mut reader = decoder.read_info().context("the screenshot is not a PNG")?;
    let mut pixels = vec![0; reader.output_buffer_size()];
    let frame = reader
        .next_frame(&mut pixels)
        .context("the screenshot's PNG data does not decode")?;
    let channels = frame.color_type.samples();
    let mut counts: HashMap<[u8; 3], usize> = HashMap::new();
    for px in pixels[..frame.buffer_size()].chunks_exact(channels) {
        let rgb = match channels {
            1 | 2 => [px[0]; 3],
            _ => [px[0], px[1], px[2]],
        };
        *counts.entry(rgb).or_default() += 1;
    }
    let n = counts.values().sum::<usize>().max(1);
    // The most common colour; ties go to the smallest value so the result is deterministic.
    let (background, count) = counts
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map_or(([255; 3], 0), |(c, k)| (*c, *k));
    Ok(ScreenshotStats {
        width: frame.width,
        height: frame.height,
        distinct_colors: counts.len(),
        background,
        non_background: (n - count) as f64 / n as f64,
    })
}

/// An error unless `shot` is `size` pixels and not blank (see [`MIN_NON_BACKGROUND`] and
/// [`MIN_DISTINCT_COLORS`]).
pub fn check_screenshot(shot: &ScreenshotStats, size: (u32, u32)) -> anyhow::Result<()> {
    if (shot.width, shot.height) != size {
        bail!(
            "the screenshot is {} x {} px, not the {} x {} px window",
            shot.width,
            shot.height,
            size.0,
            size.1
        );
    }
    if shot.non_background < MIN_NON_BACKGROUND || shot.distinct_colors < MIN_DISTINCT_COLORS {
        bail!(
            "the screenshot looks blank: {:.2} % of its pixels are off the background (at \
             least {:.0} % wanted) and it has {} distinct colours (at least {} wanted)",
            100.0 * shot.non_background,
            100.0 * MIN_NON_BACKGROUND,
            shot.distinct_colors,
            MIN_DISTINCT_COLORS
        );
    }
    Ok(())
}

/// The `file://` URL of the absolute `path`, each byte outside `A-Z a-z 0-9 - . _ ~ /`
/// percent-encoded.
pub fn file_url(path: &Path) -> String {
    #[cfg(unix)]
    let bytes = std::os::unix::ffi::OsStrExt::as_bytes(path.as_os_str()).to_vec();
    #[cfg(not(unix))]
    let bytes = path.to_string_lossy().replace('\\', "/").into_bytes();
    let mut url = String::from("file://");
    for &b in &bytes {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            url.push(char::from(b));
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    url
}

#[cfg(test)]
mod tests;
