//! `ormp plan --mission M.ron --out DIR`: the whole pipeline of `mission::pipeline` on one
//! mission file, with a progress bar per step on stderr (none with `--quiet`), the files of
//! `mission::outputs` in `--out`, a short summary on stderr and, with `--json`, `report.json`
//! on stdout.

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use mission::gonogo::SmrGoNoGo;
use mission::inputs::Inputs;
use mission::pipeline::{Observer, RunOptions, run_mission};
use mission::spec::Mission;

use super::plan::PlanArgs;

/// The default cache folder: `$ORMP_CACHE`, else `$XDG_CACHE_HOME/ormp`, else
/// `~/.cache/ormp`, else `.ormp-cache` here.
pub(crate) fn default_cache() -> PathBuf {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    var("ORMP_CACHE")
        .or_else(|| var("XDG_CACHE_HOME").map(|p| p.join("ormp")))
        .or_else(|| var("HOME").map(|p| p.join(".cache").join("ormp")))
        .unwrap_or_else(|| PathBuf::from(".ormp-cache"))
}

/// Progress bars on stderr, one per step.
pub(crate) struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    quiet: bool,
    /// Where the maps go as soon as they exist.
    out: PathBuf,
    /// A failure to draw them (reported after the run).
    maps_error: Mutex<Option<String>>,
}

impl Bars {
    pub(crate) fn new(quiet: bool, out: &Path) -> Self {
        Bars {
            bar: Mutex::new(None),
            quiet,
            out: out.to_path_buf(),
            maps_error: Mutex::new(None),
        }
    }
}

impl Observer for Bars {
    fn begin(&self, step: &str, total: Option<u64>) {
        if self.quiet {
            return;
        }
        let pb = match total {
            Some(n) => {
                let pb = ProgressBar::new(n);
                pb.set_style(
                    ProgressStyle::with_template(
                        "{spinner} {prefix:40} [{bar:30}] {pos}/{len} {msg} ({elapsed})",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                pb
            }
            None => {
                let pb = ProgressBar::new_spinner();
                pb.set_style(
                    ProgressStyle::with_template("{spinner} {prefix:40} {msg} ({elapsed})")
                        .unwrap_or_else(|_| ProgressStyle::default_spinner()),
                );
                pb
            }
        };
        pb.set_prefix(step.to_string());
        pb.enable_steady_tick(Duration::from_millis(120));
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(pb);
        }
    }

    fn progress(&self, done: u64, note: &str) {
        if let Ok(b) = self.bar.lock()
            && let Some(pb) = b.as_ref()
        {
            pb.set_position(done);
            pb.set_message(note.to_string());
        }
    }

    fn maps(&self, inputs: &Inputs, maps: &SmrGoNoGo, m: &Mission) {
        if let Err(e) = mission::outputs::write_maps(m, inputs, maps, None, &self.out)
            && let Ok(mut slot) = self.maps_error.lock()
        {
            *slot = Some(e.to_string());
        }
    }

    fn end(&self, step: &str, seconds: f64) {
        if let Ok(mut b) = self.bar.lock()
            && let Some(pb) = b.take()
        {
            pb.finish_and_clear();
            if !self.quiet {
                eprintln!("  {step:<40} {seconds:>7.1} s");
            }
        }
    }
}

/// The exit code of a failed mission (3 bad input, 4 no path, 5 simulator, 1 otherwise),
/// attached to its error for `main` (it prints as nothing).
#[derive(Debug)]
pub struct MissionExit(pub i32);

impl std::fmt::Display for MissionExit {
    fn fmt(&self, _: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        Ok(())
    }
}

/// Runs the mission and writes its files; a failure carries its [`MissionExit`] code.
pub fn run(file: &Path, a: &PlanArgs) -> anyhow::Result<()> {
    run_inner(file, a).map_err(|e| {
        let code = e
            .chain()
            .find_map(|c| c.downcast_ref::<mission::MissionError>())
            .map_or(1, mission::MissionError::exit_code);
        e.context(MissionExit(code))
    })
}

fn run_inner(file: &Path, a: &PlanArgs) -> anyhow::Result<()> {
    let mission = Mission::load(file)?;
    let cache = (!a.no_cache).then(|| a.cache_dir.clone().unwrap_or_else(default_cache));
    let bars = Bars::new(a.quiet, &a.out);
    if !a.quiet {
        eprintln!(
            "mission `{}` ({}), results into {}",
            mission.spec.name,
            file.display(),
            a.out.display()
        );
    }
    let outcome = match run_mission(&mission, &RunOptions { cache }, &bars) {
        Ok(o) => o,
        Err(mission::MissionError::Unreachable(why)) => {
            let drawn = bars.maps_error.lock().map(|s| s.is_none()).unwrap_or(false);
            let see = if drawn {
                format!(
                    " (the maps are in {}: map.png, smr.png, gonogo.png)",
                    a.out.display()
                )
            } else {
                String::new()
            };
            return Err(mission::MissionError::Unreachable(format!("{why}{see}")).into());
        }
        Err(e) => return Err(e.into()),
    };
    let json = mission::outputs::write_all(&outcome, &a.out)?;
    if !a.quiet {
        let r = mission::outputs::report(&outcome);
        let met = |m: Option<bool>| match m {
            Some(true) => "met",
            Some(false) => "NOT met",
            None => "not verified",
        };
        eprintln!(
            "path {:.0} m; MMR_v {:.4} (target {}, {}); MMR_a {} (target {}, {}); see {}",
            r.path.length,
            r.verification.mmr_v.value,
            r.targets.speed.target,
            met(r.targets.speed.met),
            r.physics
                .map_or("-".to_string(), |p| format!("{:.3}", p.mmr_a.value)),
            r.targets.accel.target,
            met(r.targets.accel.met),
            a.out.join("report.html").display()
        );
    }
    if a.json {
        use std::io::Write as _;
        match write!(std::io::stdout().lock(), "{json}") {
            Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => return Err(e.into()),
            _ => {}
        }
    }
    Ok(())
}
