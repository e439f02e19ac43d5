//! The picture and the table of `cargo bench --bench scaling`.
//!
//! `cargo run --release --example scaling_plot [CRITERION_DIR] [OUT_DIR]`
//! reads criterion's median estimates (default `$CARGO_TARGET_DIR/criterion`
//! or `target/criterion`), writes `cost_per_event.{csv,png,svg}` to
//! `OUT_DIR` (default `data/results/scaling`) and prints a Markdown table
//! of ns per event, events per second and bytes per grain.

use edgran::experiments::perf::hard_sphere_box;
use edgran::output::{write_cost_plot, CostCurve};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Physical events per iteration of the scaling bench.
const EVENTS: f64 = 20_000.0;

/// Median and its 95% interval, ns per iteration, from criterion's JSON.
fn median(dir: &Path) -> Result<[f64; 3], Box<dyn std::error::Error>> {
    let path = dir.join("new/estimates.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e} (run `cargo bench --bench scaling` first)",
            path.display()
        )
    })?;
    let json: serde_json::Value = serde_json::from_str(&text)?;
    let m = &json["median"];
    let get = |v: &serde_json::Value| {
        v.as_f64()
            .ok_or_else(|| format!("{}: no median estimate", path.display()))
    };
    Ok([
        get(&m["point_estimate"])?,
        get(&m["confidence_interval"]["lower_bound"])?,
        get(&m["confidence_interval"]["upper_bound"])?,
    ])
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let target = std::env::var("CARGO_TARGET_DIR").unwrap_or_else(|_| "target".into());
    let criterion = args
        .first()
        .map_or_else(|| Path::new(&target).join("criterion"), PathBuf::from);
    let out = args
        .get(1)
        .map_or_else(|| PathBuf::from("data/results/scaling"), PathBuf::from);
    std::fs::create_dir_all(&out)?;
    let mut csv =
        String::from("eta,n,ns_per_event,ns_low,ns_high,events_per_second,bytes_per_grain\n");
    let mut table = String::from(
        "| N | eta | ns per event (95% CI) | events per second | bytes per grain |\n|---|---|---|---|---|\n",
    );
    let mut curves = Vec::new();
    for eta in [0.26, 0.45] {
        let mut points = Vec::new();
        for n in [1_000usize, 10_000, 100_000, 1_000_000] {
            let [mid, lo, hi] = median(&criterion.join(format!("hard_spheres_eta{eta}/{n}")))?;
            let (mid, lo, hi) = (mid / EVENTS, lo / EVENTS, hi / EVENTS);
            let bytes = hard_sphere_box(n, eta)?.bytes_per_grain();
            writeln!(
                csv,
                "{eta},{n},{mid:.1},{lo:.1},{hi:.1},{:.0},{bytes:.1}",
                1e9 / mid
            )?;
            writeln!(
                table,
                "| {n} | {eta} | {mid:.0} ({lo:.0}-{hi:.0}) | {:.0} thousand | {bytes:.0} |",
                1e6 / mid
            )?;
            points.push((n as f64, mid));
        }
        curves.push(CostCurve {
            label: format!("elastic hard spheres, packing fraction {eta}"),
            points,
        });
    }
    std::fs::write(out.join("cost_per_event.csv"), csv)?;
    for ext in ["png", "svg"] {
        write_cost_plot(
            &out.join(format!("cost_per_event.{ext}")),
            "cost per event, periodic box, one core",
            &curves,
        )?;
    }
    print!("{table}");
    Ok(())
}
