//! The model's Gibbs-Thomson curve: the screening sum `S` of the edge
//! grains of a round hexagonal cluster of radius `R` grain diameters, their
//! mean lift-off threshold `E1 / sqrt(chi(S))` and their escape
//! probability per half-period under the scattered threshold
//! (docs/model-extensions.md, sections 1, 7 and 8), for several ranges of
//! the dipole kernel. The weights and factors are the engine's own
//! (`Screening::neighbor_weight`, `ChargingLaw::screening_factor_of_weight`,
//! `logistic_cdf`).
//!
//! usage: cargo run --release --example gibbs_thomson -- \
//!     [--ranges 3,5,8] [--e0 1.04] [--scatter 0.0125] [--min-factor 0.5] \
//!     [--full-neighbors 6]
//!
//! A cluster is the set of sites of a touching hexagonal lattice (spacing
//! `2a`) within `R` diameters of a centre; the curve is averaged over 16
//! centres spread over a lattice cell, so that no lattice-symmetric shape
//! is favoured. An edge grain has fewer than six touching neighbours.

use edgran::model::charge::{ChargingLaw, Screening};
use edgran::model::scatter::logistic_cdf;
use edgran::scene::{ScreeningConfig, ScreeningKernelKind};

/// Radius of a copper grain of the Fig. 5 scene, m (the curve is scale-free).
const RADIUS: f64 = 17.5e-6;

struct Options {
    ranges: Vec<f64>,
    e0: f64,
    scatter: f64,
    min_factor: f64,
    full_neighbors: u32,
}

fn parse_options() -> Result<Options, String> {
    let mut o = Options {
        ranges: vec![3.0, 5.0, 8.0],
        e0: 1.04,
        scatter: 0.0125,
        min_factor: 0.5,
        full_neighbors: 6,
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut k = 0;
    while k < args.len() {
        let value = args
            .get(k + 1)
            .ok_or_else(|| format!("{} needs a value", args[k]))?;
        let number = |v: &str| {
            v.parse::<f64>()
                .map_err(|_| format!("{}: not a number: {v}", args[k]))
        };
        match args[k].as_str() {
            "--ranges" => {
                o.ranges = value
                    .split(',')
                    .map(number)
                    .collect::<Result<Vec<_>, _>>()?
            }
            "--e0" => o.e0 = number(value)?,
            "--scatter" => o.scatter = number(value)?,
            "--min-factor" => o.min_factor = number(value)?,
            "--full-neighbors" => o.full_neighbors = number(value)? as u32,
            other => return Err(format!("unknown option {other}")),
        }
        k += 2;
    }
    Ok(o)
}

/// A point of the plate, m.
type Point = (f64, f64);

/// A round cluster: its grains and the free lattice sites just outside it.
struct Disc {
    grains: Vec<Point>,
    free: Vec<Point>,
}

/// The sites of a touching hexagonal lattice within `r` diameters of
/// `centre` (in diameters), in metres, and the free sites just outside.
fn disc(r: f64, centre: Point) -> Disc {
    let sigma = 2.0 * RADIUS;
    let n = r.ceil() as i64 + 2;
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    for j in -2 * n..=2 * n {
        for i in -2 * n..=2 * n {
            let x = i as f64 + 0.5 * j as f64;
            let y = j as f64 * 3f64.sqrt() / 2.0;
            let (dx, dy) = (x - centre.0, y - centre.1);
            let d2 = dx * dx + dy * dy;
            if d2 <= r * r {
                inside.push((x * sigma, y * sigma));
            } else if d2 <= (r + 1.5) * (r + 1.5) {
                outside.push((x * sigma, y * sigma));
            }
        }
    }
    Disc {
        grains: inside,
        free: outside,
    }
}

/// The screening sum at `p` from the grains `sites` (skipping `p` itself)
/// and its number of touching neighbours among them.
fn screening_sum(p: (f64, f64), sites: &[(f64, f64)], screening: &Screening) -> (f64, usize) {
    let sigma = 2.0 * RADIUS;
    let touch2 = (1.1 * sigma) * (1.1 * sigma);
    let (mut s, mut contacts) = (0.0, 0);
    for q in sites {
        let d2 = (p.0 - q.0).powi(2) + (p.1 - q.1).powi(2);
        if d2 == 0.0 {
            continue;
        }
        s += screening.neighbor_weight(d2, RADIUS, RADIUS);
        if d2 < touch2 {
            contacts += 1;
        }
    }
    (s, contacts)
}

/// Means over the edge grains of one cluster.
#[derive(Default)]
struct EdgeMean {
    grains: f64,
    edge: f64,
    /// Mean screening sum of an edge grain (fewer than six contacts).
    sum: f64,
    /// Mean escape probability per half-period of an edge grain.
    escape: f64,
    /// Mean screening sum of a grain that has just settled on a free site
    /// outside the cluster touching two of its grains (in a groove of
    /// the edge): the least bound grain of a growing edge.
    adatom: f64,
}

fn edge_mean(
    r: f64,
    centre: (f64, f64),
    screening: &Screening,
    law: &ChargingLaw,
    o: &Options,
) -> EdgeMean {
    let Disc {
        grains: sites,
        free,
    } = disc(r, centre);
    let mut m = EdgeMean {
        grains: sites.len() as f64,
        ..EdgeMean::default()
    };
    for &p in &sites {
        let (s, contacts) = screening_sum(p, &sites, screening);
        if contacts < 6 {
            m.edge += 1.0;
            m.sum += s;
            m.escape += escape_probability(s, law, o);
        }
    }
    m.sum /= m.edge;
    m.escape /= m.edge;
    let grooves: Vec<f64> = free
        .iter()
        .map(|&p| screening_sum(p, &sites, screening))
        .filter(|&(_, contacts)| contacts == 2)
        .map(|(s, _)| s)
        .collect();
    m.adatom = grooves.iter().sum::<f64>() / grooves.len() as f64;
    m
}

/// Mean lift-off threshold `E1 / sqrt(chi(S))`, in units of `E1`.
fn threshold(s: f64, law: &ChargingLaw) -> f64 {
    1.0 / law.screening_factor_of_weight(s).sqrt()
}

/// Probability per half-period that a resting grain of screening sum `s`
/// lifts: its scattered threshold lies below the amplitude.
fn escape_probability(s: f64, law: &ChargingLaw, o: &Options) -> f64 {
    logistic_cdf((o.e0 - threshold(s, law)) / o.scatter)
}

fn main() {
    let o = match parse_options() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("gibbs_thomson: {e}");
            std::process::exit(2);
        }
    };
    println!(
        "# E0 = {} E1, s = {} E1, chi_min = {}, n_full = {}; edge grains of hexagonal discs, mean over 16 centres",
        o.e0, o.scatter, o.min_factor, o.full_neighbors
    );
    println!("# columns: kernel range (contact distances), cluster radius R (diameters), grains, edge grains (< 6 contacts);");
    println!("#   edge: mean S, E1/sqrt(chi) at that S (units of E1), escape per half-period at that S, mean escape of the edge grains;");
    println!("#   groove adatom (a grain settled outside touching 2): mean S, threshold, escape per half-period");
    let radii = [1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0];
    for &range in &o.ranges {
        let config = ScreeningConfig {
            enabled: true,
            min_factor: o.min_factor,
            full_neighbors: o.full_neighbors,
            kernel: ScreeningKernelKind::Dipole,
            kernel_range: range,
            ..ScreeningConfig::default()
        };
        let law = ChargingLaw::new(&config);
        let screening = law.screening.expect("screening is on");
        let curve: Vec<(f64, EdgeMean)> = radii
            .iter()
            .map(|&r| {
                let mut total = EdgeMean::default();
                let centres = 16;
                for c in 0..centres {
                    let centre = (
                        (c % 4) as f64 / 4.0,
                        (c / 4) as f64 / 4.0 * 3f64.sqrt() / 2.0,
                    );
                    let m = edge_mean(r, centre, &screening, &law, &o);
                    let w = 1.0 / centres as f64;
                    total.grains += w * m.grains;
                    total.edge += w * m.edge;
                    total.sum += w * m.sum;
                    total.escape += w * m.escape;
                    total.adatom += w * m.adatom;
                }
                (r, total)
            })
            .collect();
        for (r, m) in &curve {
            println!(
                "{range:5.1} {r:5.1} {:6.0} {:5.0} {:6.3} {:7.4} {:10.3e} {:10.3e} | {:6.3} {:7.4} {:10.3e}",
                m.grains,
                m.edge,
                m.sum,
                threshold(m.sum, &law),
                escape_probability(m.sum, &law, &o),
                m.escape,
                m.adatom,
                threshold(m.adatom, &law),
                escape_probability(m.adatom, &law, &o),
            );
        }
    }
}
