//! The runs of a sweep: `--vary` specifications, their cartesian product,
//! the seeds of the replicas, and the shards of a Slurm array.
//!
//! Owns the numbering of runs. Run `k` of a sweep with `P` grid points and
//! `K` seeds per point is replica `k % K` of grid point `k / K`; grid points
//! are numbered like nested loops over the `--vary` options in the order
//! given, the first one outermost. Nothing here reads a scene or runs a
//! simulation.

use crate::error::{Error, Result};
use crate::numerics::grid::EvenGrid;
use crate::output::write_float;

/// One `--vary key=...`: a scene key and the values it takes, each as the
/// text of a `--set key=value` override.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Vary {
    /// The scene key, `section.key`.
    pub key: String,
    /// The values, in order, as `--set` value texts.
    pub values: Vec<String>,
    /// The specification as given, for the results file.
    pub spec: String,
}

/// The message for a malformed `--vary`.
fn vary_error(spec: &str, reason: impl std::fmt::Display) -> Error {
    Error::Scene(format!("--vary {spec}: {reason}"))
}

/// A finite number of a range, or an error naming its role (`A`, `B`).
fn range_end(spec: &str, role: &str, text: &str) -> Result<f64> {
    match text.trim().parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(x) => Err(vary_error(spec, format!("{role} must be finite, got {x}"))),
        Err(_) => Err(vary_error(
            spec,
            format!("{role} is not a number: `{}`", text.trim()),
        )),
    }
}

/// `N` evenly spaced values from `a` to `b`, both ends exact, each the
/// double nearest to its exact decimal value (so that `0.1:0.9:9` gives
/// `0.3`, not `0.30000000000000004`; see [`EvenGrid`]).
fn linear_range(a: f64, b: f64, n: usize) -> Vec<f64> {
    if n <= 1 {
        return vec![a; n];
    }
    EvenGrid::new(a, b, n - 1).points()
}

impl Vary {
    /// Parses `key=A:B:N` (`N` evenly spaced values from `A` to `B`, both
    /// included; `A < B`, or `A = B` with `N = 1`) or `key=v1,v2,...` (the
    /// listed values, each read like a `--set` value, so it may be a number,
    /// `true`, or a word such as `gas`). A range whose ends are integers
    /// and whose steps are whole gives integers (`grains.count=100:400:4`).
    /// The key itself is checked against the scene schema later, by the
    /// `--set` machinery.
    pub fn parse(spec: &str) -> Result<Vary> {
        let (key, values) = spec.split_once('=').ok_or_else(|| {
            vary_error(spec, "expected section.key=A:B:N or section.key=v1,v2,...")
        })?;
        let key = key.trim();
        if key.is_empty() {
            return Err(vary_error(spec, "the key is empty"));
        }
        let values = if values.contains(':') {
            Self::range_values(spec, values)?
        } else {
            let list: Vec<String> = values.split(',').map(|v| v.trim().to_string()).collect();
            if let Some(k) = list.iter().position(String::is_empty) {
                return Err(vary_error(spec, format!("value {} is empty", k + 1)));
            }
            list
        };
        Ok(Vary {
            key: key.to_string(),
            values,
            spec: spec.to_string(),
        })
    }

    /// The values of `A:B:N` as override texts.
    fn range_values(spec: &str, range: &str) -> Result<Vec<String>> {
        let parts: Vec<&str> = range.split(':').collect();
        let [a_text, b_text, n_text] = parts[..] else {
            return Err(vary_error(
                spec,
                format!("a range is A:B:N, got {} fields", parts.len()),
            ));
        };
        let a = range_end(spec, "A", a_text)?;
        let b = range_end(spec, "B", b_text)?;
        let n: usize = n_text.trim().parse().map_err(|_| {
            vary_error(
                spec,
                format!("N is not a whole number: `{}`", n_text.trim()),
            )
        })?;
        match n {
            0 => return Err(vary_error(spec, "N must be at least 1, got 0")),
            1 if a != b => {
                return Err(vary_error(
                    spec,
                    format!("N = 1 needs A = B, got A = {a:?}, B = {b:?}"),
                ))
            }
            _ if n > 1 && a >= b => {
                return Err(vary_error(
                    spec,
                    format!("A must be less than B, got A = {a:?}, B = {b:?}"),
                ))
            }
            _ => {}
        }
        let values = linear_range(a, b, n);
        let integers = [a_text, b_text]
            .iter()
            .all(|t| t.trim().parse::<i64>().is_ok())
            && values.iter().all(|v| v.fract() == 0.0 && v.abs() < 9e15);
        Ok(values
            .into_iter()
            .map(|v| {
                if integers {
                    format!("{}", v as i64)
                } else {
                    let mut text = Vec::new();
                    write_float(&mut text, v);
                    String::from_utf8(text).expect("a float is ASCII")
                }
            })
            .collect())
    }
}

/// The cartesian product of the `--vary` options times `seeds` replicas.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SweepGrid {
    /// The options, in the order given (the first varies slowest).
    pub varies: Vec<Vary>,
    /// Replicas per grid point, at least 1.
    pub seeds: usize,
}

/// One run of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlannedRun {
    /// Run index `k`, from 0.
    pub index: usize,
    /// Grid point `k / seeds`.
    pub point: usize,
    /// Replica `k % seeds`, from 0.
    pub replica: usize,
}

impl SweepGrid {
    /// Checks that keys are distinct and `seeds >= 1`.
    pub fn new(varies: Vec<Vary>, seeds: usize) -> Result<Self> {
        if seeds == 0 {
            return Err(Error::Scene("--seeds: must be at least 1, got 0".into()));
        }
        for (i, v) in varies.iter().enumerate() {
            if varies[..i].iter().any(|u| u.key == v.key) {
                return Err(vary_error(&v.spec, format!("`{}` is varied twice", v.key)));
            }
        }
        Ok(SweepGrid { varies, seeds })
    }

    /// Number of grid points (1 without any `--vary`).
    pub fn point_count(&self) -> usize {
        self.varies.iter().map(|v| v.values.len()).product()
    }

    /// Number of runs, points times seeds.
    pub fn run_count(&self) -> usize {
        self.point_count() * self.seeds
    }

    /// The value of each varied key at grid point `point`, in `--vary`
    /// order.
    pub fn point_values(&self, point: usize) -> Vec<&str> {
        let mut rest = point;
        let mut values = vec![""; self.varies.len()];
        // The last option varies fastest.
        for (slot, v) in values.iter_mut().zip(&self.varies).rev() {
            *slot = &v.values[rest % v.values.len()];
            rest /= v.values.len();
        }
        values
    }

    /// The `--set` overrides `key=value` of grid point `point`.
    pub fn point_overrides(&self, point: usize) -> Vec<String> {
        self.varies
            .iter()
            .zip(self.point_values(point))
            .map(|(v, value)| format!("{}={value}", v.key))
            .collect()
    }

    /// Run `index` of the sweep.
    pub fn run(&self, index: usize) -> PlannedRun {
        PlannedRun {
            index,
            point: index / self.seeds,
            replica: index % self.seeds,
        }
    }
}

/// The increment of SplitMix64, `2^64 / golden ratio`.
const SPLITMIX_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// The output function of SplitMix64 (Steele, Lea and Flood 2014; the
/// seeder of the xoshiro generators): a bijective 64-bit mix.
fn splitmix64_mix(state: u64) -> u64 {
    let mut z = state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Output `n` (from 1) of SplitMix64 started at `seed`.
pub fn splitmix64_output(seed: u64, n: u64) -> u64 {
    splitmix64_mix(seed.wrapping_add(n.wrapping_mul(SPLITMIX_GAMMA)))
}

/// The seed of run `index` of a sweep of a scene with seed `scene_seed`:
/// output `index + 1` of SplitMix64 started at `scene_seed`, shifted right
/// by one bit so it is a valid `run.seed` (0 to 2^63 - 1). It depends on
/// nothing but these two numbers, so neither thread count nor sharding
/// changes a run.
pub fn run_seed(scene_seed: u64, index: usize) -> u64 {
    splitmix64_output(scene_seed, index as u64 + 1) >> 1
}

/// Slice `index` of `count` of a sweep (`--shard I/N`): the runs `k` with
/// `k % N == I`. Interleaving spreads the expensive corners of a grid over
/// all shards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, from 0 (a Slurm array's `SLURM_ARRAY_TASK_ID` for `--array=0-(N-1)`).
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

impl Shard {
    /// The whole sweep, `0/1`.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N` with `0 <= I < N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let error = |reason: &str| Error::Scene(format!("--shard {text}: {reason}"));
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| error("expected I/N, e.g. 0/4"))?;
        let parse = |t: &str, what: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| error(&format!("{what} is not a whole number: `{}`", t.trim())))
        };
        let (index, count) = (parse(i, "I")?, parse(n, "N")?);
        if count == 0 {
            return Err(error("N must be at least 1"));
        }
        if index >= count {
            return Err(error(&format!(
                "I must lie in 0..{} (0-based, as SLURM_ARRAY_TASK_ID of --array=0-{})",
                count - 1,
                count - 1
            )));
        }
        Ok(Shard { index, count })
    }

    /// Whether run `run` belongs to this shard.
    pub fn holds(&self, run: usize) -> bool {
        run % self.count == self.index
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_sequence() {
        // First outputs of Vigna's splitmix64.c with x = 0.
        assert_eq!(splitmix64_output(0, 1), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64_output(0, 2), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(run_seed(0, 0), 0xE220_A839_7B1D_CDAF >> 1);
        // And the rand_xoshiro implementation, for other seeds.
        use rand::{Rng, SeedableRng};
        for seed in [1u64, 42, u64::MAX / 3] {
            let mut reference = rand_xoshiro::SplitMix64::seed_from_u64(seed);
            for n in 1..=5 {
                assert_eq!(splitmix64_output(seed, n), reference.next_u64());
            }
        }
    }

    #[test]
    fn ranges_and_lists() {
        let v = Vary::parse("field.amplitude=1e5:2e5:3").unwrap();
        assert_eq!(v.key, "field.amplitude");
        assert_eq!(v.values, ["100000.0", "150000.0", "200000.0"]);
        let v = Vary::parse("grains.count=100:400:4").unwrap();
        assert_eq!(v.values, ["100", "200", "300", "400"]);
        let v = Vary::parse("grains.init=rest, gas").unwrap();
        assert_eq!(v.values, ["rest", "gas"]);
        let v = Vary::parse("field.phase=0.1:0.3:3").unwrap();
        assert_eq!(v.values.last().unwrap(), "0.3");
        // Grid values print as the decimals they stand for.
        let v = Vary::parse("contact.plate_restitution=0.8:1.2:5").unwrap();
        assert_eq!(v.values, ["0.8", "0.9", "1.0", "1.1", "1.2"]);
        let v = Vary::parse("contact.plate_restitution=0.1:0.9:9").unwrap();
        assert_eq!(v.values[2], "0.3");
        assert_eq!(v.values[6], "0.7");
        assert_eq!(Vary::parse("field.phase=2:2:1").unwrap().values, ["2"]);
    }

    #[test]
    fn bad_specs_name_the_reason() {
        let reason = |spec: &str| Vary::parse(spec).unwrap_err().to_string();
        assert!(reason("field.amplitude").contains("expected section.key=A:B:N"));
        assert!(reason("field.amplitude=1:2:0").contains("N must be at least 1"));
        assert!(reason("field.amplitude=3:1:4").contains("A must be less than B"));
        assert!(reason("field.amplitude=x:1:4").contains("A is not a number: `x`"));
        assert!(reason("field.amplitude=1:2:2.5").contains("N is not a whole number"));
        assert!(reason("field.amplitude=1:2").contains("A:B:N, got 2 fields"));
        assert!(reason("field.amplitude=1,,2").contains("value 2 is empty"));
        assert!(reason("field.amplitude=1:nan:2").contains("B must be finite"));
    }

    #[test]
    fn the_first_option_varies_slowest() {
        let grid = SweepGrid::new(
            vec![
                Vary::parse("a.x=1,2").unwrap(),
                Vary::parse("a.y=10,20,30").unwrap(),
            ],
            2,
        )
        .unwrap();
        assert_eq!(grid.run_count(), 12);
        assert_eq!(grid.point_values(0), ["1", "10"]);
        assert_eq!(grid.point_values(2), ["1", "30"]);
        assert_eq!(grid.point_values(3), ["2", "10"]);
        assert_eq!(grid.point_overrides(5), ["a.x=2", "a.y=30"]);
        assert_eq!(
            grid.run(7),
            PlannedRun {
                index: 7,
                point: 3,
                replica: 1
            }
        );
        assert!(SweepGrid::new(vec![Vary::parse("a.x=1").unwrap(); 2], 1).is_err());
        assert!(SweepGrid::new(vec![], 0).is_err());
    }

    #[test]
    fn shards_partition_the_runs() {
        let shards: Vec<Shard> = (0..3)
            .map(|i| Shard::parse(&format!("{i}/3")).unwrap())
            .collect();
        for run in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.holds(run)).count(), 1);
        }
        assert!(Shard::parse("3/3")
            .unwrap_err()
            .to_string()
            .contains("0..2"));
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("1").is_err());
        assert!(Shard::parse("a/2").is_err());
    }
}
