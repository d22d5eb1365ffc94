//! ORMP case studies as library code: each study is a config plus a `run` function writing
//! to `target/case-studies/<name>/` with a `manifest.json` (config, seed, git revision), so
//! `cargo test` can run a tiny version of each.

pub mod bench;
pub mod bench_dpgmm;
pub mod bench_narx;
pub mod bench_physarum;
pub mod bench_rrt;
pub mod ch2;
pub mod ch3;
pub mod ch4;
pub mod ch5;
pub mod check_html;
pub mod figures;
pub mod maps;
pub mod synth;
pub mod tidy;
pub mod validate;

use std::path::{Path, PathBuf};

use anyhow::bail;

/// `<workspace>/target/case-studies`.
pub fn case_studies_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("target")
        .join("case-studies")
}

/// Runs the study `name` (quick or full size) under `root/name` and returns its summary.
/// `slopes` is the reading of Table 4.3's slope column for `ch4` (default percent grade;
/// the as-printed degrees go to `root/ch4_as_printed`); other studies refuse it.
pub fn run_case_study(
    name: &str,
    quick: bool,
    seed: u64,
    root: &Path,
    slopes: Option<terrain_field::tables::SlopeUnit>,
) -> anyhow::Result<serde_json::Value> {
    if slopes.is_some() && name != "ch4" {
        bail!("--slopes is an option of the ch4 study only (not of `{name}`)");
    }
    match name {
        "maps" => {
            let cfg = if quick {
                maps::MapsConfig::quick(seed)
            } else {
                maps::MapsConfig::full(seed)
            };
            maps::run(&cfg, &root.join("maps"))
        }
        "ch2" => {
            let cfg = if quick {
                ch2::Ch2Config::quick(seed)
            } else {
                ch2::Ch2Config::full(seed)
            };
            ch2::run(&cfg, &root.join("ch2"))
        }
        "ch3" => {
            let cfg = if quick {
                ch3::Ch3Config::quick(seed)
            } else {
                ch3::Ch3Config::full(seed)
            };
            Ok(serde_json::to_value(ch3::run(&cfg, &root.join("ch3"))?)?)
        }
        "ch4" => {
            let cfg = if quick {
                ch4::Ch4Config::quick(seed)
            } else {
                ch4::Ch4Config::full(seed)
            };
            let cfg = match slopes {
                Some(unit) => cfg.with_slopes(unit),
                None => cfg,
            };
            Ok(serde_json::to_value(ch4::run(
                &cfg,
                &root.join(cfg.dir_name()),
            )?)?)
        }
        "ch5" => {
            let cfg = if quick {
                ch5::Ch5Config::quick(seed)
            } else {
                ch5::Ch5Config::full(seed)
            };
            Ok(serde_json::to_value(ch5::run(&cfg, &root.join("ch5"))?)?)
        }
        other => bail!("unknown case study `{other}`; available: maps, ch2, ch3, ch4, ch5"),
    }
}

/// The git revision of the working tree (`unknown` outside a checkout), for manifests.
pub fn git_revision() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Writes `manifest.json` in `dir`: the study, its config, seed and git revision.
pub fn write_manifest(
    dir: &Path,
    study: &str,
    config: &impl serde::Serialize,
    outputs: &[String],
) -> anyhow::Result<()> {
    write_manifest_with(dir, study, config, outputs, serde_json::Value::Null)
}

/// [`write_manifest`] plus the fields of the JSON object `extra` (e.g. timings).
pub fn write_manifest_with(
    dir: &Path,
    study: &str,
    config: &impl serde::Serialize,
    outputs: &[String],
    extra: serde_json::Value,
) -> anyhow::Result<()> {
    let mut m = serde_json::json!({
        "study": study,
        "config": config,
        "git_revision": git_revision(),
        "outputs": outputs,
    });
    if let (Some(obj), serde_json::Value::Object(more)) = (m.as_object_mut(), extra) {
        obj.extend(more);
    }
    ormp_core::fsio::write_atomic(
        dir.join("manifest.json"),
        (serde_json::to_string_pretty(&m)? + "\n").as_bytes(),
    )?;
    Ok(())
}
