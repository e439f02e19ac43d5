//! `edgran coarsening SERIES.csv`: power-law fits of `N(t)` and `<R>(t)`.

use crate::analysis::{fit_coarsening, read_series_csv, CoarseningFit, PowerLawFit};
use crate::error::{Error, Result};
use crate::output::{counted, write_coarsening_plot};
use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `edgran coarsening`.
#[derive(Debug, clap::Args)]
pub struct CoarseningArgs {
    /// The time-series CSV of a run (columns `t`, `clusters`,
    /// `mean_radius`, found by name).
    pub series: PathBuf,
    /// Start of the fit window, s (default: the first row).
    #[arg(long, value_name = "T1")]
    pub from: Option<f64>,
    /// End of the fit window, s (default: the last row).
    #[arg(long, value_name = "T2")]
    pub to: Option<f64>,
    /// Count time from `T0` (s), e.g. the instant of a quench: the fits and
    /// the plot use `t - T0`, and rows at or before `T0` are left out. The
    /// window (`--from`, `--to`) stays in the series' own time.
    #[arg(long, value_name = "T0")]
    pub t0: Option<f64>,
    /// Draw both series on log-log axes with the fits (`.png` or `.svg`).
    #[arg(short = 'o', long = "output", value_name = "PLOT")]
    pub output: Option<PathBuf>,
}

/// One line of the report, e.g.
/// `N(t)   ~ t^(-0.981 +- 0.031)   (42 points, t in [1, 10] s)`.
fn fit_line(out: &mut String, name: &str, fit: Option<&PowerLawFit>) {
    match fit {
        Some(f) => {
            let _ = writeln!(
                out,
                "{name} ~ t^({:.4} +- {:.4})   prefactor {:.4e}   ({}, t in [{:?}, {:?}] s)",
                f.exponent,
                f.exponent_error,
                f.prefactor(),
                counted(f.points as u64, "point"),
                f.span[0],
                f.span[1]
            );
        }
        None => {
            let _ = writeln!(
                out,
                "{name}: no fit (fewer than two rows with clusters at distinct t > 0 in the window)"
            );
        }
    }
}

/// The text `edgran coarsening` prints for `fit`.
///
/// `t0` is the time origin of the fits (`t - t0`), shown in the
/// header when it is not zero; `window` is in the series' own time.
pub fn coarsening_report(origin: &str, window: [f64; 2], t0: f64, fit: &CoarseningFit) -> String {
    let mut out = String::new();
    let rows = match (window[0].is_finite(), window[1].is_finite()) {
        (true, true) => format!("t in [{:?}, {:?}] s", window[0], window[1]),
        (true, false) => format!("t >= {:?} s", window[0]),
        (false, true) => format!("t <= {:?} s", window[1]),
        (false, false) => "all rows".to_string(),
    };
    let _ = writeln!(
        out,
        "# {origin}: power-law fits over {rows} (rows with N = 0 or <R> = 0 skipped; errors are standard errors)"
    );
    if t0 != 0.0 {
        let _ = writeln!(
            out,
            "# t counted from {t0:?} s: the fits are in t - {t0:?} s (their spans below too)"
        );
    }
    fit_line(&mut out, "N(t)  ", fit.clusters.as_ref());
    fit_line(&mut out, "<R>(t)", fit.mean_radius.as_ref());
    out.push_str(
        "# the letter: <R> ~ t^(1/2); N ~ t^(-1) in vacuum, N ~ t^(-1/2) in an open cell\n",
    );
    out
}

/// Runs `edgran coarsening`.
pub fn run(args: CoarseningArgs) -> Result<()> {
    if let Some(path) = &args.output {
        super::outputs::check_file(path)?;
    }
    let series = read_series_csv(&args.series)?;
    let from = args.from.unwrap_or(f64::NEG_INFINITY);
    let to = args.to.unwrap_or(f64::INFINITY);
    if from.is_nan() || to.is_nan() || from > to {
        return Err(Error::Input(format!(
            "{}: the fit window [--from, --to] = [{from}, {to}] is empty: --from must not exceed --to",
            args.series.display()
        )));
    }
    let t0 = args.t0.unwrap_or(0.0);
    if !t0.is_finite() {
        return Err(Error::Input(format!(
            "--t0 must be a finite time in s, got {t0}"
        )));
    }
    let series = series.counted_from(t0);
    let fit = fit_coarsening(&series, from - t0, to - t0);
    let text = coarsening_report(&args.series.display().to_string(), [from, to], t0, &fit);
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| Error::Output(format!("standard output: {e}")))?;
    if let Some(path) = &args.output {
        let time_axis = if t0 == 0.0 {
            "t (s)".to_string()
        } else {
            format!("t - {t0:?} s (s)")
        };
        write_coarsening_plot(path, &series, &fit, [from - t0, to - t0], &time_axis)?;
    }
    Ok(())
}
