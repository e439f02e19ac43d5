//! The CSV tables of `edgran ripening`.
//!
//! Owns their columns and layout: floats in shortest round-trip form
//! ([`crate::output::write_float`]), rows in the order of the analysis
//! (snapshots in time order, windows in order), so the same snapshots
//! give the same bytes. Each table starts with a `#` line saying what a
//! row is; docs/coarsening.md, "Ripening diagnostics", gives the columns.

use crate::analysis::ripening::{Ripening, Tracks, WagnerLaw, BIN_WIDTH};
use crate::error::{Error, Result};
use crate::output::write_float;
use std::path::Path;

/// The file names of the tables, in the order they are written.
pub const TABLES: [&str; 7] = [
    "tracks.csv",
    "windows.csv",
    "growth.csv",
    "distribution.csv",
    "mass.csv",
    "dissolution.csv",
    "dissolution-fits.csv",
];

/// A CSV text being built.
struct Table(Vec<u8>);

/// One field of a row.
enum Cell<'a> {
    /// A float.
    F(f64),
    /// A count or index.
    U(usize),
    /// Text.
    S(&'a str),
}

impl Table {
    fn new(comment: &str, header: &str) -> Table {
        Table(format!("# {comment}\n{header}\n").into_bytes())
    }

    fn row(&mut self, cells: &[Cell]) {
        for (k, c) in cells.iter().enumerate() {
            if k > 0 {
                self.0.push(b',');
            }
            match c {
                Cell::F(x) => write_float(&mut self.0, *x),
                Cell::U(n) => crate::output::write_integer(&mut self.0, *n),
                Cell::S(s) => self.0.extend_from_slice(s.as_bytes()),
            }
        }
        self.0.push(b'\n');
    }

    fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, &self.0).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }
}

use Cell::{F, S, U};

/// The tracks table: one row per cluster per snapshot, and a `death` row
/// where a cluster has dissolved.
fn tracks_table(tracks: &Tracks) -> Table {
    let mut t = Table::new(
        "one row per cluster per snapshot; a death row (size 0) at the first snapshot without a dissolved cluster; from: the tracks it came from, ;-separated",
        "track,snapshot,time,event,size,radius,x,y,from",
    );
    for r in &tracks.rows {
        let from: Vec<String> = r.from.iter().map(|k| k.to_string()).collect();
        let from = from.join(";");
        t.row(&[
            U(r.track),
            U(r.snapshot),
            F(r.time),
            S(r.event.name()),
            U(r.size),
            F(r.radius),
            F(r.centre[0]),
            F(r.centre[1]),
            S(&from),
        ]);
    }
    t
}

/// One row per window: its fits and means.
fn windows_table(r: &Ripening) -> Table {
    let mut t = Table::new(
        "one row per window; growth dR/dt = D (1/R_c - 1/R); KS distance of u = R/<R> to the 2D Wagner form (critical at 1%); areas of dissolving clusters",
        "window,from,to,snapshots,mean_radius,mean_radius_min,mean_radius_max,growth_points,D,D_error,R_c,R_c_error,R_c_over_mean_radius,sizes,sizes_per_snapshot,ks,ks_critical,sizes_without_mergers,ks_without_mergers,ks_critical_without_mergers,n_mean_r2,in_clusters,gas_density,gas_excess,dissolving_fitted,dissolving_too_short,mean_area_slope,mean_relative_residual",
    );
    for (k, w) in r.windows.iter().enumerate() {
        let g = w.growth;
        let nan = f64::NAN;
        let (d, de, rc, rce) = g.map_or((nan, nan, nan, nan), |g| {
            (g.d, g.d_error, g.critical_radius, g.critical_radius_error)
        });
        let n = w.dissolution.len() as f64;
        let slope = w.dissolution.iter().map(|f| f.slope()).sum::<f64>() / n;
        let residual = w
            .dissolution
            .iter()
            .map(|f| f.relative_residual())
            .sum::<f64>()
            / n;
        let (s, m) = (&w.sizes, &w.sizes_without_mergers);
        t.row(&[
            U(k + 1),
            F(w.window.from),
            F(w.window.to),
            U(w.snapshots),
            F(w.mean_radius),
            F(w.mean_radius_range[0]),
            F(w.mean_radius_range[1]),
            U(w.growth_points.len()),
            F(d),
            F(de),
            F(rc),
            F(rce),
            F(rc / w.mean_radius),
            U(s.u.len()),
            F(s.effective_n),
            F(s.ks),
            F(s.critical),
            U(m.u.len()),
            F(m.ks),
            F(m.critical),
            F(w.mass.n_mean_r2),
            F(w.mass.in_clusters),
            F(w.mass.gas_density),
            F(w.mass.gas_excess),
            U(w.dissolution.len()),
            U(w.dissolution_too_short),
            F(slope),
            F(residual),
        ]);
    }
    t
}

/// The finite differences of the growth fits.
fn growth_table(r: &Ripening) -> Table {
    let mut t = Table::new(
        "one row per track per pair of consecutive snapshots (interval: the first snapshot), in the window of its midpoint",
        "window,track,interval,time,radius,inverse_radius,rate,weight",
    );
    for (k, w) in r.windows.iter().enumerate() {
        for p in &w.growth_points {
            t.row(&[
                U(k + 1),
                U(p.track),
                U(p.interval),
                F(p.time),
                F(p.radius),
                F(p.inverse_radius),
                F(p.rate),
                F(p.weight),
            ]);
        }
    }
    t
}

/// The histograms of `u = R/<R>` with the Wagner law's bin means.
fn distribution_table(r: &Ripening) -> Table {
    let mut t = Table::new(
        "probability density of u = R/<R> per bin, all clusters and without those in a merger, and the Wagner form's mean over the bin",
        "window,u_low,u_high,density,density_without_mergers,wagner",
    );
    let law = WagnerLaw::new();
    for (k, w) in r.windows.iter().enumerate() {
        let bins = w
            .sizes
            .counts
            .len()
            .max(w.sizes_without_mergers.counts.len());
        for b in 0..bins {
            let (lo, hi) = (b as f64 * BIN_WIDTH, (b + 1) as f64 * BIN_WIDTH);
            t.row(&[
                U(k + 1),
                F(lo),
                F(hi),
                F(w.sizes.density(b)),
                F(w.sizes_without_mergers.density(b)),
                F(law.bin_density(lo, hi)),
            ]);
        }
    }
    t
}

/// Mass and gas per snapshot.
fn mass_table(r: &Ripening) -> Table {
    let p = &r.plateau;
    let mut text = Vec::new();
    write_float(&mut text, p.density);
    if p.error.is_finite() {
        text.extend_from_slice(b" 1/m^2 (standard error ");
        write_float(&mut text, p.error);
        text.extend_from_slice(b"), the mean of the snapshots from t = ");
    } else {
        text.extend_from_slice(b" 1/m^2 (one snapshot: no error), from t = ");
    }
    write_float(&mut text, p.from);
    let mut t = Table::new(
        &format!(
            "one row per snapshot; gas_excess over the plateau n_inf = {} s",
            String::from_utf8_lossy(&text)
        ),
        "time,clusters,mean_radius,n_mean_r2,cluster_area,in_clusters,gas_density,gas_excess",
    );
    for m in &r.mass {
        t.row(&[
            F(m.time),
            U(m.clusters),
            F(m.mean_radius),
            F(m.n_mean_r2),
            F(m.cluster_area),
            U(m.in_clusters),
            F(m.gas_density),
            F(m.gas_excess),
        ]);
    }
    t
}

/// The points and the fits of the dissolving clusters.
fn dissolution_tables(r: &Ripening) -> (Table, Table) {
    let mut points = Table::new(
        "area pi R^2 of each dissolving cluster over its fitted points, with the fitted line",
        "window,track,time,area,fit",
    );
    let mut fits = Table::new(
        "one straight line A = a + b t per dissolving cluster",
        "window,track,last_seen,gone,points,slope,slope_error,intercept,vanishing_time,relative_residual",
    );
    for (k, w) in r.windows.iter().enumerate() {
        for f in &w.dissolution {
            for &(time, area) in &f.points {
                points.row(&[
                    U(k + 1),
                    U(f.track),
                    F(time),
                    F(area),
                    F(f.line.value(time)),
                ]);
            }
            fits.row(&[
                U(k + 1),
                U(f.track),
                F(f.last_seen),
                F(f.gone),
                U(f.points.len()),
                F(f.slope()),
                F(f.line.slope_error()),
                F(f.line.intercept),
                F(f.vanishing_time()),
                F(f.relative_residual()),
            ]);
        }
    }
    (points, fits)
}

/// Writes every table of [`TABLES`] into the folder `out`.
pub fn write_ripening_tables(out: &Path, tracks: &Tracks, r: &Ripening) -> Result<()> {
    let (points, fits) = dissolution_tables(r);
    let tables = [
        tracks_table(tracks),
        windows_table(r),
        growth_table(r),
        distribution_table(r),
        mass_table(r),
        points,
        fits,
    ];
    for (name, table) in TABLES.iter().zip(&tables) {
        table.write(&out.join(name))?;
    }
    Ok(())
}
