//! The cases of a study: a full-factorial grid of the discrete parameters crossed with
//! a Latin-hypercube or Monte-Carlo sample of the random ones.
//!
//! The expansion is pure and deterministic (a seeded SplitMix64 generator, no global
//! state), so every path that runs a study — all cores, a shard, a cluster task — sees
//! the same case ids with the same values.

use crate::lang::numfmt::Num;

/// One value a varied parameter takes in a case.
#[derive(Clone, Debug, PartialEq)]
pub struct Level {
    /// As written in the results table (the number in the study's unit, or the text).
    pub cell: String,
    /// The override expression in the model language (`3.5e-5*(inch)`, `true`).
    pub expr: String,
}

impl Level {
    /// A number, in `unit` (a model-language expression) when given.
    pub fn number(x: f64, unit: Option<&str>) -> Level {
        let expr = match unit {
            Some(u) => format!("{x:?}*({u})"),
            None => format!("{x:?}"),
        };
        Level {
            cell: Num(x).to_string(),
            expr,
        }
    }
    /// A model-language expression or a boolean, used as written.
    pub fn text(s: &str) -> Level {
        Level {
            cell: s.to_string(),
            expr: s.to_string(),
        }
    }
}

/// A random parameter's distribution.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    Uniform { low: f64, high: f64 },
    Normal { mean: f64, std: f64 },
}

impl Distribution {
    /// The value at cumulative probability `p` in (0, 1).
    pub fn quantile(&self, p: f64) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => low + p * (high - low),
            Distribution::Normal { mean, std } => mean + std * standard_normal_quantile(p),
        }
    }
}

/// How a parameter varies.
#[derive(Clone, Debug, PartialEq)]
pub enum Variation {
    /// Every level in turn (a list, or a range expanded to a list).
    Levels(Vec<Level>),
    /// Drawn from a distribution, in `unit` when given.
    Random {
        distribution: Distribution,
        unit: Option<String>,
    },
}

/// How random parameters are sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sampling {
    /// Each parameter's range cut into `samples` equal-probability strata, one draw per
    /// stratum, strata paired at random between parameters (McKay, Beckman & Conover 1979).
    LatinHypercube,
    /// Independent draws.
    MonteCarlo,
}

/// A varied parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct Varied {
    pub name: String,
    /// The unit its numbers are given in (`inch`), when the study names one.
    pub unit: Option<String>,
    pub variation: Variation,
}

impl Varied {
    /// Its column in the results table: the name, with the unit in brackets when the
    /// numbers are not in the model's own units (`eResidual [inch]`).
    pub fn column(&self) -> String {
        match &self.unit {
            Some(u) => format!("{} [{u}]", self.name),
            None => self.name.clone(),
        }
    }
}

/// One case: its id (0-based, the row order of the results table) and one level per
/// varied parameter, in the study's order.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    pub id: usize,
    pub levels: Vec<Level>,
}

/// All cases: the factorial grid of the `Levels` parameters (the last one varies
/// fastest) crossed with `samples` draws of the `Random` ones (the sample index varies
/// fastest, so every grid point sees the same draws: common random numbers).
pub fn expand(varied: &[Varied], sampling: Sampling, samples: usize, seed: u64) -> Vec<Case> {
    let random: Vec<(usize, &Distribution, Option<&str>)> = varied
        .iter()
        .enumerate()
        .filter_map(|(k, v)| match &v.variation {
            Variation::Random { distribution, unit } => Some((k, distribution, unit.as_deref())),
            Variation::Levels(_) => None,
        })
        .collect();
    let draws = if random.is_empty() {
        vec![Vec::new()]
    } else {
        let probabilities = match sampling {
            Sampling::LatinHypercube => latin_hypercube(random.len(), samples, seed),
            Sampling::MonteCarlo => monte_carlo(random.len(), samples, seed),
        };
        probabilities
            .into_iter()
            .map(|row| {
                row.iter()
                    .zip(&random)
                    .map(|(&p, (_, d, unit))| Level::number(d.quantile(p), *unit))
                    .collect::<Vec<Level>>()
            })
            .collect()
    };
    let grid_sizes: Vec<usize> = varied
        .iter()
        .filter_map(|v| match &v.variation {
            Variation::Levels(l) => Some(l.len()),
            Variation::Random { .. } => None,
        })
        .collect();
    let grid_points: usize = grid_sizes.iter().product();
    let mut cases = Vec::with_capacity(grid_points * draws.len());
    for g in 0..grid_points {
        let grid_index = mixed_radix(g, &grid_sizes);
        for draw in &draws {
            let (mut gi, mut ri) = (grid_index.iter(), draw.iter());
            let levels = varied
                .iter()
                .map(|v| match &v.variation {
                    Variation::Levels(l) => l[*gi.next().expect("one index per grid axis")].clone(),
                    Variation::Random { .. } => {
                        ri.next().expect("one draw per random parameter").clone()
                    }
                })
                .collect();
            cases.push(Case {
                id: cases.len(),
                levels,
            });
        }
    }
    cases
}

/// The number of cases [`expand`] gives, without building them (for limits).
pub fn case_count(varied: &[Varied], samples: usize) -> Option<usize> {
    let mut n: usize = 1;
    let mut any_random = false;
    for v in varied {
        match &v.variation {
            Variation::Levels(l) => n = n.checked_mul(l.len())?,
            Variation::Random { .. } => any_random = true,
        }
    }
    if any_random {
        n = n.checked_mul(samples)?;
    }
    Some(n)
}

/// Digits of `k` in the mixed radix `sizes`, the last digit fastest.
fn mixed_radix(mut k: usize, sizes: &[usize]) -> Vec<usize> {
    let mut digits = vec![0; sizes.len()];
    for (d, &s) in digits.iter_mut().zip(sizes).rev() {
        *d = k % s;
        k /= s;
    }
    digits
}

/// `samples` rows of `dims` cumulative probabilities, one draw per stratum and dimension.
fn latin_hypercube(dims: usize, samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    let mut rows = vec![vec![0.0; dims]; samples];
    for d in 0..dims {
        let mut strata: Vec<usize> = (0..samples).collect();
        rng.shuffle(&mut strata);
        for (row, &s) in rows.iter_mut().zip(&strata) {
            row[d] = (s as f64 + rng.open_unit()) / samples as f64;
        }
    }
    rows
}

fn monte_carlo(dims: usize, samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    (0..samples)
        .map(|_| (0..dims).map(|_| rng.open_unit()).collect())
        .collect()
}

/// Steele, Lea & Flood's SplitMix64: tiny, fast, and the same sequence on every platform.
struct SplitMix64(u64);

impl SplitMix64 {
    fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in the open interval (0, 1): the midpoints of 2^53 equal cells, so the
    /// normal quantile is always finite.
    fn open_unit(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Fisher–Yates.
    fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = (self.next_u64() % (i as u64 + 1)) as usize;
            v.swap(i, j);
        }
    }
}

/// The standard normal quantile Φ⁻¹(p), p in (0, 1): Acklam's rational approximation
/// (relative error below 1.2e-9, far below any sampling error of a study).
pub fn standard_normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.38357751867269e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    const P_LOW: f64 = 0.02425;
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn levels(name: &str, xs: &[f64]) -> Varied {
        Varied {
            name: name.into(),
            unit: None,
            variation: Variation::Levels(xs.iter().map(|&x| Level::number(x, None)).collect()),
        }
    }

    fn random(name: &str, d: Distribution) -> Varied {
        Varied {
            name: name.into(),
            unit: None,
            variation: Variation::Random {
                distribution: d,
                unit: None,
            },
        }
    }

    #[test]
    fn factorial_is_every_combination_last_fastest() {
        let v = [levels("a", &[1.0, 2.0]), levels("b", &[10.0, 20.0, 30.0])];
        let cases = expand(&v, Sampling::MonteCarlo, 0, 0);
        let cells: Vec<(String, String)> = cases
            .iter()
            .map(|c| (c.levels[0].cell.clone(), c.levels[1].cell.clone()))
            .collect();
        let want: Vec<(String, String)> = [(1, 10), (1, 20), (1, 30), (2, 10), (2, 20), (2, 30)]
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect();
        assert_eq!(cells, want);
        assert!(cases.iter().enumerate().all(|(k, c)| c.id == k));
        assert_eq!(case_count(&v, 0), Some(6));
    }

    #[test]
    fn latin_hypercube_puts_one_draw_in_every_stratum() {
        let n = 50;
        let p = latin_hypercube(3, n, 7);
        for d in 0..3 {
            let mut strata: Vec<usize> = p.iter().map(|r| (r[d] * n as f64) as usize).collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {d}");
        }
        assert_eq!(p, latin_hypercube(3, n, 7), "same seed, same design");
        assert_ne!(p, latin_hypercube(3, n, 8));
    }

    #[test]
    fn monte_carlo_sample_has_the_distribution_moments() {
        let v = [
            levels("speed", &[1.0, 2.0]),
            random(
                "u",
                Distribution::Uniform {
                    low: 2.0,
                    high: 4.0,
                },
            ),
            random(
                "g",
                Distribution::Normal {
                    mean: 5.0,
                    std: 0.5,
                },
            ),
        ];
        let n = 20_000;
        let cases = expand(&v, Sampling::MonteCarlo, n, 42);
        assert_eq!(cases.len(), 2 * n);
        // Common random numbers: both grid points see the same draws.
        assert_eq!(cases[3].levels[1], cases[n + 3].levels[1]);
        let col = |k: usize| -> Vec<f64> {
            cases[..n]
                .iter()
                .map(|c| c.levels[k].cell.parse::<f64>().unwrap())
                .collect()
        };
        let (u, g) = (col(1), col(2));
        let mean = |x: &[f64]| x.iter().sum::<f64>() / x.len() as f64;
        let var = |x: &[f64]| {
            let m = mean(x);
            x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64
        };
        // Standard errors: uniform mean 2/√12/√n ≈ 0.004, normal sd ≈ 0.5/√(2n) ≈ 0.0025.
        assert!((mean(&u) - 3.0).abs() < 0.02, "{}", mean(&u));
        assert!((var(&u) - 4.0 / 12.0).abs() < 0.01, "{}", var(&u));
        assert!(u.iter().all(|&x| (2.0..4.0).contains(&x)));
        assert!((mean(&g) - 5.0).abs() < 0.02, "{}", mean(&g));
        assert!((var(&g).sqrt() - 0.5).abs() < 0.015, "{}", var(&g).sqrt());
    }

    #[test]
    fn normal_quantile_matches_tabulated_values() {
        // Abramowitz & Stegun table 26.5.
        for (p, x) in [
            (0.5, 0.0),
            (0.975, 1.959963984540054),
            (0.995, 2.5758293035489),
            (0.9999, 3.719016485455709),
            (0.01, -2.326347874040841),
            (1e-10, -6.361340902404056),
        ] {
            let got = standard_normal_quantile(p);
            assert!(
                (got - x).abs() < 2e-9 * (1.0 + x.abs()),
                "Φ⁻¹({p}) = {got}, want {x}"
            );
        }
    }

    #[test]
    fn numbers_with_units_become_expressions() {
        let l = Level::number(1.9e-5, Some("inch"));
        assert_eq!(l.cell, "1.9e-5");
        assert_eq!(l.expr, "1.9e-5*(inch)");
        assert_eq!(Level::number(30000.0, None).expr, "30000.0");
    }
}
