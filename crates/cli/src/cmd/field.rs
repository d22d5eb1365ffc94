//! `ormp field ...`: KL spectra of grid correlation matrices and seeded realizations.

use std::path::PathBuf;

use anyhow::{Context as _, bail};
use clap::{Args, Subcommand, ValueEnum};
use ormp_core::budget;
use serde_json::json;
use terrain_field::asc::write_asc;
use terrain_field::kernel::Kernel;
use terrain_field::kl::{KlExpansion, KlMethod, KlOptions, check_dense_memory};
use terrain_field::spec::FieldSpec;

use crate::output::{emit_json, ensure_dir};
use ormp_viz::{LegendKind, RasterStyle, render_raster};

#[derive(Debug, Subcommand)]
pub enum FieldCmd {
    /// Retained KL eigenvalues of the correlation matrix of an NX x NY grid (Eqs. 2.2-2.3, 3.6-3.7).
    Kl(KlArgs),
    /// Writes N realizations of the field in a RON spec as ESRI ASCII grids.
    Sample(SampleArgs),
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum KernelName {
    /// Squared exponential exp(-(dx/lx)^2 - (dy/ly)^2).
    Se,
    /// Separable exponential exp(-|dx|/lx - |dy|/ly) (Ornstein-Uhlenbeck).
    Exp,
    /// Radial exponential exp(-r), r = sqrt((dx/lx)^2 + (dy/ly)^2).
    ExpRadial,
    /// Matern 3/2 on r.
    Matern32,
    /// Matern 5/2 on r.
    Matern52,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum KlSolver {
    /// Kronecker shortcut for separable kernels, dense/Lanczos otherwise.
    Auto,
    /// Dense KL on the cell centres as arbitrary points (Lanczos for the retained pairs).
    Dense,
    /// Full dense eigendecomposition (slow beyond a few thousand points).
    Full,
}

#[derive(Debug, Args)]
pub struct KlArgs {
    /// Correlation kernel.
    #[arg(long, value_enum, default_value = "se")]
    kernel: KernelName,
    /// Correlation lengths along x and y, each positive and finite, e.g. `10,10` (same unit
    /// as --spacing).
    #[arg(long, value_name = "LX,LY", allow_hyphen_values = true)]
    lengths: String,
    /// Grid size NXxNY, each side at least 1, e.g. `60x60`. Grids whose solver would need
    /// more memory than the budget (env ORMP_MAX_MEMORY, default 8G) are refused.
    #[arg(long, value_name = "NXxNY", allow_hyphen_values = true)]
    grid: String,
    /// Cell spacing, positive and finite.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    spacing: f64,
    /// Retained energy fraction in (0, 1] (Sec. 3.1.2 uses 0.95).
    #[arg(long, default_value_t = 0.95, allow_negative_numbers = true)]
    energy: f64,
    /// Eigen-solver.
    #[arg(long, value_enum, default_value = "auto")]
    solver: KlSolver,
    /// Write the JSON here instead of stdout.
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct SampleArgs {
    /// Field specification (RON): grid, mean, std, kernel, method, and optionally the
    /// `quantity` and `unit` of the values (the legend of `--png` figures).
    #[arg(long)]
    spec: PathBuf,
    /// Number of realizations, at least 1 (e.g. 10 or 1e3).
    #[arg(
        long,
        default_value_t = 1,
        allow_negative_numbers = true,
        value_parser = super::args::positive_count
    )]
    n: usize,
    /// Seed (0 to 2^64 - 1); realization k uses stream k of it.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = super::args::seed)]
    seed: u64,
    /// Output directory for `realization_NNNN.asc`.
    #[arg(long)]
    out: PathBuf,
    /// Also draw each realization as `realization_NNNN.png`.
    #[arg(long)]
    png: bool,
}

pub fn run(cmd: FieldCmd) -> anyhow::Result<()> {
    match cmd {
        FieldCmd::Kl(a) => kl(a),
        FieldCmd::Sample(a) => sample(a),
    }
}

fn parse_pair<T: std::str::FromStr>(
    text: &str,
    sep: char,
    flag: &str,
    example: &str,
) -> anyhow::Result<(T, T)> {
    let parts: Vec<&str> = text.split(sep).map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse(), b.parse()) {
            (Ok(a), Ok(b)) => Ok((a, b)),
            _ => bail!("{flag} `{text}`: expected two numbers like `{example}`"),
        },
        _ => bail!("{flag} `{text}`: expected two values separated by `{sep}`, like `{example}`"),
    }
}

fn kl(a: KlArgs) -> anyhow::Result<()> {
    let (lx, ly) = parse_pair::<f64>(&a.lengths, ',', "--lengths", "10,10")?;
    if !(lx.is_finite() && lx > 0.0 && ly.is_finite() && ly > 0.0) {
        bail!(
            "--lengths `{}`: correlation lengths must be positive and finite",
            a.lengths
        );
    }
    let (nx, ny) = parse_pair::<usize>(&a.grid.to_ascii_lowercase(), 'x', "--grid", "60x60")
        .map_err(|e| anyhow::anyhow!("{e} (whole numbers of at least 1)"))?;
    if nx == 0 || ny == 0 {
        bail!("--grid `{}`: each side needs at least 1 cell", a.grid);
    }
    if !(a.spacing.is_finite() && a.spacing > 0.0) {
        bail!(
            "--spacing {}: the cell spacing must be positive and finite",
            a.spacing
        );
    }
    if !(a.energy > 0.0 && a.energy <= 1.0) {
        bail!(
            "--energy {}: the retained energy fraction must lie in (0, 1]",
            a.energy
        );
    }
    let kernel = match a.kernel {
        KernelName::Se => Kernel::SquaredExponential { lx, ly },
        KernelName::Exp => Kernel::Exponential { lx, ly },
        KernelName::ExpRadial => Kernel::ExponentialRadial { lx, ly },
        KernelName::Matern32 => Kernel::Matern32 { lx, ly },
        KernelName::Matern52 => Kernel::Matern52 { lx, ly },
    };
    let method = match a.solver {
        KlSolver::Auto | KlSolver::Dense => KlMethod::Auto,
        KlSolver::Full => KlMethod::Full,
    };
    let opts = KlOptions {
        energy: a.energy,
        method,
        max_terms: None,
    };
    let kl = match a.solver {
        KlSolver::Auto => KlExpansion::on_grid(nx, ny, a.spacing, &kernel, &opts)?,
        KlSolver::Dense | KlSolver::Full => {
            let Some(n) = nx.checked_mul(ny) else {
                bail!("--grid `{}`: the number of points overflows", a.grid);
            };
            // Memory first (the estimate in the error), then time.
            check_dense_memory(n)?;
            if n > 20_000 {
                bail!(
                    "--solver dense on {nx} x {ny} points needs a {n} x {n} matrix; use --solver auto"
                );
            }
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|k| [(k % nx) as f64 * a.spacing, (k / nx) as f64 * a.spacing])
                .collect();
            KlExpansion::new(&pts, &kernel, &opts)?
        }
    };
    let value = json!({
        "n_terms": kl.n_terms(),
        "energy": kl.energy_fraction(),
        "trace": kl.trace(),
        "n_points": kl.n_points(),
        "eigenvalues": kl.eigenvalues(),
    });
    emit_json(&value, a.out.as_deref())
}

fn sample(a: SampleArgs) -> anyhow::Result<()> {
    let (spec, label) = FieldSpec::load_with_label(&a.spec).map_err(|e| {
        // Parse errors name `file:line:column`; a bad value names only its field.
        let file = a.spec.display().to_string();
        let named = e.to_string().contains(&file);
        let e = anyhow::Error::from(e);
        if named {
            e
        } else {
            e.context(format!("field spec {file}"))
        }
    })?;
    let n = a.n;
    // The listing of the files written (one `.asc` and maybe one `.png` per realization).
    let per_file = a.out.as_os_str().len() + 64;
    budget::check(
        format!("the list of {n} realizations' file names"),
        budget::bytes_for::<u8>(&[n, per_file, if a.png { 2 } else { 1 }]),
    )?;
    ensure_dir(&a.out)?;
    let bar = indicatif::ProgressBar::new(n as u64).with_message("realizations");
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} [{elapsed_precise}]")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let sampler = spec.sampler()?;
    let mut files = Vec::new();
    // Realizations are generated in batches of the pool size, so memory stays bounded and
    // realization k is always stream k of the seed.
    let batch = rayon::current_num_threads().max(1) * 2;
    let mut k0 = 0;
    while k0 < n {
        let k1 = k0.saturating_add(batch).min(n);
        let grids = spec.sample_range(&sampler, k0..k1, a.seed)?;
        for (k, g) in (k0..k1).zip(grids) {
            let path = a.out.join(format!("realization_{k:04}.asc"));
            write_asc(&path, &g).with_context(|| format!("writing realization {k}"))?;
            files.push(path.display().to_string());
            if a.png {
                let png = path.with_extension("png");
                let style = RasterStyle {
                    title: format!("{} realization {k} (seed {})", a.spec.display(), a.seed),
                    value_label: label.legend(),
                    legend: LegendKind::Continuous {
                        min: None,
                        max: None,
                    },
                    max_side_px: 700,
                };
                render_raster(&g, &style, &png)?;
                files.push(png.display().to_string());
            }
            bar.inc(1);
        }
        k0 = k1;
    }
    bar.finish_and_clear();
    let value = json!({ "n": n, "seed": a.seed, "method": format!("{:?}", sampler.method()), "files": files });
    emit_json(&value, None)
}
