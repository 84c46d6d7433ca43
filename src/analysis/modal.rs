//! Eigenvalues and modes of a linear model: exclusion of clock and rigid-body states,
//! balancing, faer's eigendecomposition, damping, whirl direction.

use faer::{c64, Mat};

use super::linearize::LinearModel;

/// Whirl direction of a mode relative to the spin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Whirl {
    /// Orbit turns in the direction of spin.
    Forward,
    /// Orbit turns against the spin.
    Backward,
    /// Neither clearly (planar or elliptic orbit, or a degenerate pair at zero speed).
    Mixed,
    /// The mode has no whirl pair components, or it is not oscillatory.
    None,
}

impl Whirl {
    pub fn label(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::Mixed => "mixed",
            Whirl::None => "-",
        }
    }
    /// Classifies a whirl measure in [−1, 1] (+1 forward).
    pub fn from_measure(m: Option<f64>) -> Self {
        match m {
            None => Whirl::None,
            Some(v) if v > 0.5 => Whirl::Forward,
            Some(v) if v < -0.5 => Whirl::Backward,
            Some(_) => Whirl::Mixed,
        }
    }
}

/// One eigenvalue with its eigenvector and derived quantities.
#[derive(Clone, Debug)]
pub struct Mode {
    pub lambda: c64,
    /// Damped natural frequency `Im λ` (rad/s), natural frequency `|λ|`, damping ratio
    /// `−Re λ / |λ|`.
    pub omega_d: f64,
    pub omega_n: f64,
    pub zeta: f64,
    /// Eigenvector in the physical state coordinates (reduced state list).
    pub vector: Vec<c64>,
    /// Eigenvector in balanced coordinates, unit 2-norm (for comparisons).
    pub balanced: Vec<c64>,
    /// Whirl measure in [−1, 1] (+1: forward); `None` without whirl pairs.
    pub whirl_measure: Option<f64>,
    pub whirl: Whirl,
    /// Name of the state with the largest balanced component (among the whirl-pair
    /// states when there are any).
    pub dominant_state: String,
    /// 1 for an eigenvalue of the feedback loop (the strongly connected sets of states
    /// holding rotor coordinates, see [`loop_states`]), 0 for one of the states outside it (e.g. a
    /// transparent notch). The eigenvector of a loop mode is given on the loop states,
    /// that of an outside mode on the outside states.
    pub loop_share: f64,
}

impl Mode {
    /// `Re λ / |λ|`, the negative damping ratio (0 for a zero eigenvalue, which lies on
    /// the imaginary axis).
    pub fn relative_real(&self) -> f64 {
        let norm = self.lambda.norm();
        if norm > 0.0 {
            self.lambda.re / norm
        } else {
            0.0
        }
    }
    /// Oscillatory: `Im λ > 10⁻³·|λ|` (damping ratio below 0.9999995); smaller imaginary
    /// parts are numerical splitting of repeated real eigenvalues.
    pub fn is_oscillatory(&self) -> bool {
        self.lambda.im.abs() > OSC_RATIO * self.omega_n
    }
    /// Part of the feedback loop (more than half of the eigenvector in loop states).
    pub fn in_loop(&self) -> bool {
        self.loop_share > 0.5
    }
}

/// See [`Mode::is_oscillatory`].
pub const OSC_RATIO: f64 = 1e-3;

/// The states of the strongly connected components of the influence graph of `A` (edge
/// j → i when `A[i][j]` is not a structural zero), among `kept`, that contain a rotor
/// coordinate (a whirl-pair state; `pairs` index into `kept`). In a closed-loop model
/// this is the loop through rotor, sensors, controller and actuators; the other states
/// (filters in open measurement chains, an unused notch) form triangular blocks whose
/// eigenvalues do not interact with the loop. Without whirl pairs every state counts.
pub fn loop_states(lin: &LinearModel, kept: &[usize], pairs: &[(usize, usize)]) -> Vec<bool> {
    let n = kept.len();
    // Tarjan's algorithm, iterative.
    let adj: Vec<Vec<usize>> = (0..n)
        .map(|j| {
            (0..n)
                .filter(|&i| i != j && !lin.a_zero[kept[i]][kept[j]])
                .collect()
        })
        .collect();
    let mut index = vec![usize::MAX; n];
    let mut low = vec![0usize; n];
    let mut on_stack = vec![false; n];
    let mut stack = Vec::new();
    let mut comp = vec![usize::MAX; n];
    let mut ncomp = 0;
    let mut counter = 0;
    for root in 0..n {
        if index[root] != usize::MAX {
            continue;
        }
        let mut work: Vec<(usize, usize)> = vec![(root, 0)];
        index[root] = counter;
        low[root] = counter;
        counter += 1;
        stack.push(root);
        on_stack[root] = true;
        while let Some(&mut (v, ref mut next)) = work.last_mut() {
            if *next < adj[v].len() {
                let w = adj[v][*next];
                *next += 1;
                if index[w] == usize::MAX {
                    index[w] = counter;
                    low[w] = counter;
                    counter += 1;
                    stack.push(w);
                    on_stack[w] = true;
                    work.push((w, 0));
                } else if on_stack[w] {
                    low[v] = low[v].min(index[w]);
                }
            } else {
                work.pop();
                if let Some(&(u, _)) = work.last() {
                    low[u] = low[u].min(low[v]);
                }
                if low[v] == index[v] {
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        comp[w] = ncomp;
                        if w == v {
                            break;
                        }
                    }
                    ncomp += 1;
                }
            }
        }
    }
    if pairs.is_empty() {
        return vec![true; n];
    }
    let mut rotor_comp = vec![false; ncomp];
    for &(a, b) in pairs {
        rotor_comp[comp[a]] = true;
        rotor_comp[comp[b]] = true;
    }
    comp.iter().map(|&c| rotor_comp[c]).collect()
}

/// The modes of a linear model after exclusion of clock and rigid-body states.
#[derive(Clone, Debug)]
pub struct ModalResult {
    pub modes: Vec<Mode>,
    /// States of `A` kept (indices into [`LinearModel::state_names`]) and their names.
    pub kept: Vec<usize>,
    pub kept_names: Vec<String>,
    /// Excluded states with the reason (`"clock"`: derivative depends on no state;
    /// `"rigid"`: the state influences no derivative). Each carries an exact eigenvalue 0.
    pub excluded: Vec<(String, &'static str)>,
    /// Whirl pairs used (names of the Y-like and Z-like states).
    pub whirl_pairs: Vec<(String, String)>,
}

impl ModalResult {
    /// Largest real part of all eigenvalues (stability: `< 0`).
    pub fn max_real(&self) -> f64 {
        self.modes
            .iter()
            .map(|m| m.lambda.re)
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// Largest `Re λ / |λ|` of all eigenvalues (see
    /// [`super::campbell::Stability::of`] for the verdict with a round-off tolerance).
    pub fn max_relative_real(&self) -> f64 {
        self.modes
            .iter()
            .map(Mode::relative_real)
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// The mode of the feedback loop with the smallest damping ratio (oscillatory or real).
    pub fn least_damped(&self) -> Option<&Mode> {
        self.modes.iter().filter(|m| m.in_loop()).min_by(|a, b| {
            a.zeta
                .partial_cmp(&b.zeta)
                .unwrap_or(std::cmp::Ordering::Equal)
        })
    }
}

/// The exclusion rule: repeatedly removes states whose row of `A` is a structural zero
/// (clocks, constants) or whose column is (rigid-body positions). Returns (kept, excluded).
pub fn reduce(lin: &LinearModel) -> (Vec<usize>, Vec<(usize, &'static str)>) {
    let n = lin.a.nrows();
    let mut keep: Vec<bool> = vec![true; n];
    let mut excluded = Vec::new();
    loop {
        let mut changed = false;
        for j in 0..n {
            if !keep[j] {
                continue;
            }
            let row_zero = (0..n).all(|k| !keep[k] || lin.a_zero[j][k]);
            let col_zero = (0..n).all(|k| !keep[k] || lin.a_zero[k][j]);
            if row_zero || col_zero {
                keep[j] = false;
                excluded.push((j, if row_zero { "clock" } else { "rigid" }));
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    ((0..n).filter(|&j| keep[j]).collect(), excluded)
}

/// Osborne balancing with powers of 2 (LAPACK `gebal` without permutation): returns the
/// scaling `d` such that `D⁻¹·A·D` has rows and columns of comparable norms.
pub fn balance(a: &mut Mat<f64>) -> Vec<f64> {
    let n = a.nrows();
    let mut d = vec![1.0; n];
    let radix = 2.0f64;
    for _sweep in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let (mut cc, mut rr) = (c, r);
            while cc < rr / radix {
                cc *= radix;
                rr /= radix;
                f *= radix;
            }
            while cc >= rr * radix {
                cc /= radix;
                rr *= radix;
                f /= radix;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                d[i] *= f;
                for j in 0..n {
                    a[(i, j)] /= f;
                }
                for j in 0..n {
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    d
}

/// Detects whirl pairs among state names: two states whose names differ only in one
/// character `y`↔`z` (or `Y`↔`Z`) in their last path segment, that character standing at
/// the end of the segment or before an upper-case letter, digit or `_`/`[` (so `rotor.y`,
/// `rotor.vy`, `rotor.thetaY`, `rotor.omegaY` pair with their `z` twins).
pub fn detect_whirl_pairs(names: &[String]) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    for (i, a) in names.iter().enumerate() {
        let seg_start = a.rfind('.').map(|p| p + 1).unwrap_or(0);
        let bytes = a.as_bytes();
        for k in seg_start..bytes.len() {
            let (from, to) = match bytes[k] {
                b'y' => (b'y', b'z'),
                b'Y' => (b'Y', b'Z'),
                _ => continue,
            };
            let next_ok = k + 1 == bytes.len()
                || matches!(bytes[k + 1], b'A'..=b'Z' | b'0'..=b'9' | b'_' | b'[');
            if !next_ok {
                continue;
            }
            let mut b = bytes.to_vec();
            debug_assert_eq!(b[k], from);
            b[k] = to;
            let Ok(twin) = String::from_utf8(b) else {
                continue;
            };
            if let Some(j) = names.iter().position(|n| *n == twin) {
                if !pairs.contains(&(i, j)) {
                    pairs.push((i, j));
                }
            }
        }
    }
    pairs
}

/// Whirl measure of an eigenvector: the weighted mean over pairs of
/// `−2·Im(conj(v_Y)·v_Z)/(|v_Y|²+|v_Z|²)`, weights the pairs' balanced magnitudes.
/// `spin_sign` is the sign of the spin speed (forward means with the spin).
pub fn whirl_measure(
    vector: &[c64],
    balanced: &[c64],
    pairs: &[(usize, usize)],
    spin_sign: f64,
) -> Option<f64> {
    let mut num = 0.0;
    let mut den = 0.0;
    for &(iy, iz) in pairs {
        let (vy, vz) = (vector[iy], vector[iz]);
        let mag = vy.norm_sqr() + vz.norm_sqr();
        if mag == 0.0 {
            continue;
        }
        let s = -2.0 * (vy.conj() * vz).im / mag;
        let w = balanced[iy].norm_sqr() + balanced[iz].norm_sqr();
        num += w * s;
        den += w;
    }
    if den <= 1e-12 {
        None
    } else {
        let sign = if spin_sign < 0.0 { -1.0 } else { 1.0 };
        Some(sign * num / den)
    }
}

/// Eigen-analysis of a linear model. `whirl_pairs`: explicit (Y-name, Z-name) pairs, or
/// `None` to detect them from the state names. `spin_sign`: sign of the spin speed.
pub fn modes(
    lin: &LinearModel,
    whirl_pairs: Option<&[(String, String)]>,
    spin_sign: f64,
) -> Result<ModalResult, String> {
    let (kept, excluded) = reduce(lin);
    let names: Vec<String> = kept.iter().map(|&k| lin.state_names[k].clone()).collect();
    let pairs: Vec<(usize, usize)> = match whirl_pairs {
        Some(ps) => {
            let mut out = Vec::new();
            for (y, z) in ps {
                let iy = names.iter().position(|n| n == y);
                let iz = names.iter().position(|n| n == z);
                match (iy, iz) {
                    (Some(a), Some(b)) => out.push((a, b)),
                    _ => {
                        return Err(format!(
                            "whirl pair {y}:{z}: both must be states of the linear model \
                             (not excluded); states are: {}",
                            names.join(", ")
                        ))
                    }
                }
            }
            out
        }
        None => detect_whirl_pairs(&names),
    };
    let n = kept.len();
    if (0..n).any(|i| (0..n).any(|j| !lin.a[(kept[i], kept[j])].is_finite())) {
        return Err("the state matrix has non-finite entries".into());
    }
    // The loop block and the rest are decoupled triangular blocks (see `loop_states`):
    // their eigenvalues are computed separately, exactly, which also keeps repeated
    // eigenvalues of one block (four identical notches) from mixing into the other.
    let in_loop = loop_states(lin, &kept, &pairs);
    let mut out = Vec::with_capacity(n);
    for part in [true, false] {
        let idx: Vec<usize> = (0..n).filter(|&i| in_loop[i] == part).collect();
        let m = idx.len();
        if m == 0 {
            continue;
        }
        let mut ab = Mat::from_fn(m, m, |i, j| lin.a[(kept[idx[i]], kept[idx[j]])]);
        let d = balance(&mut ab);
        let eig = ab
            .eigen()
            .map_err(|e| format!("eigendecomposition failed: {e:?}"))?;
        let s = eig.S();
        let u = eig.U();
        let block_pairs: Vec<(usize, usize)> = pairs
            .iter()
            .copied()
            .filter(|&(a, b)| in_loop[a] == part && in_loop[b] == part)
            .collect();
        for k in 0..m {
            let lambda = s.column_vector()[k];
            let mut bal = vec![c64::new(0.0, 0.0); n];
            let mut vector = vec![c64::new(0.0, 0.0); n];
            let norm = (0..m).map(|i| u[(i, k)].norm_sqr()).sum::<f64>().sqrt();
            let norm = if norm > 0.0 { norm } else { 1.0 };
            for (i, &g) in idx.iter().enumerate() {
                bal[g] = u[(i, k)] / norm;
                vector[g] = bal[g] * d[i];
            }
            // Dominant state: among the whirl-pair states when there are any (the rotor's
            // coordinates name a rotor mode better than a filter state does).
            let pair_states: Vec<usize> = block_pairs.iter().flat_map(|&(a, b)| [a, b]).collect();
            let candidates: Vec<usize> = if pair_states.is_empty() {
                idx.clone()
            } else {
                pair_states
            };
            let dom = candidates
                .iter()
                .copied()
                .max_by(|&a, &b| {
                    bal[a]
                        .norm_sqr()
                        .partial_cmp(&bal[b].norm_sqr())
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .map(|i| names[i].clone())
                .unwrap_or_default();
            let omega_n = lambda.norm();
            let zeta = if omega_n > 0.0 {
                -lambda.re / omega_n
            } else {
                0.0
            };
            let osc = lambda.im.abs() > OSC_RATIO * omega_n;
            let wm = if osc {
                whirl_measure(&vector, &bal, &block_pairs, spin_sign)
            } else {
                None
            };
            // A negative-frequency twin whirls the other way in this convention; report
            // the direction of its positive-frequency conjugate.
            let wm = wm.map(|v| if lambda.im < 0.0 { -v } else { v });
            out.push(Mode {
                lambda,
                omega_d: lambda.im,
                omega_n,
                zeta,
                vector,
                balanced: bal,
                whirl_measure: wm,
                whirl: if osc {
                    Whirl::from_measure(wm)
                } else {
                    Whirl::None
                },
                dominant_state: dom,
                loop_share: if part { 1.0 } else { 0.0 },
            });
        }
    }
    Ok(ModalResult {
        modes: out,
        kept_names: names.clone(),
        kept,
        excluded: excluded
            .into_iter()
            .map(|(j, why)| (lin.state_names[j].clone(), why))
            .collect(),
        whirl_pairs: pairs
            .iter()
            .map(|&(a, b)| (names[a].clone(), names[b].clone()))
            .collect(),
    })
}
