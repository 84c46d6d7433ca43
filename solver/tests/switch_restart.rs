//! The cheap restart after a switch of the right-hand side (`Bdf::restart_after_switch`)
//! against the full restart (`Bdf::reinit`) on a relay with hysteresis, whose switching
//! times are known in closed form.

use spindle_solver::*;

/// Relaxation rate λ (1/s).
const LAMBDA: f64 = 50.0;

/// `y′ = −λ(y − z)` towards the relay level `z`, which switches to 1 when `y` falls to
/// 0.25 and to 0 when it rises to 0.75 (the two thresholds are the root functions). As an ODE `z` is the relay state itself; as a
/// DAE it is an algebraic unknown with `0 = z − level`, which jumps at every switch.
struct Relay {
    level: f64,
    algebraic: bool,
}

impl DaeSystem for Relay {
    fn size(&self) -> usize {
        if self.algebraic {
            2
        } else {
            1
        }
    }
    fn mass(&self) -> MassMatrix {
        if self.algebraic {
            MassMatrix::Diagonal(vec![1.0, 0.0])
        } else {
            MassMatrix::Identity
        }
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        let z = if self.algebraic { y[1] } else { self.level };
        f[0] = -LAMBDA * (y[0] - z);
        if self.algebraic {
            f[1] = self.level - y[1];
        }
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut dyn JacobianSink) -> bool {
        j.add(0, 0, -LAMBDA);
        if self.algebraic {
            j.add(0, 1, LAMBDA);
            j.add(1, 1, -1.0);
        }
        true
    }
    fn root_count(&self) -> usize {
        2
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - 0.25;
        g[1] = y[0] - 0.75;
    }
}

/// Runs from y = 0.5 with the relay at 0 to t = 1 s; returns the switching times and
/// the statistics.
fn run(algebraic: bool, cheap: bool) -> (Vec<f64>, Stats) {
    let system = Relay {
        level: 0.0,
        algebraic,
    };
    let y0: Vec<f64> = if algebraic { vec![0.5, 0.0] } else { vec![0.5] };
    let options = Options {
        rtol: RTOL,
        atol: Tolerance::Scalar(1e-10),
        ..Default::default()
    };
    let mut s = Bdf::new(system, 0.0, &y0, options).unwrap();
    let mut times = Vec::new();
    loop {
        match s.advance_to(1.0).unwrap() {
            StepOutcome::Root(ev) => {
                // the relay switches on y falling through 0.25 or rising through 0.75;
                // the other crossings of the thresholds leave it as it is
                let switches = ev
                    .fired
                    .iter()
                    .zip(&ev.directions)
                    .any(|(&i, &d)| (i == 0 && d < 0) || (i == 1 && d > 0));
                if switches {
                    times.push(ev.t);
                    let level = 1.0 - s.system().level;
                    s.system_mut().level = level;
                }
                let y = s.y().to_vec();
                if cheap {
                    s.restart_after_switch(ev.t, &y).unwrap();
                } else {
                    s.reinit(ev.t, &y).unwrap();
                }
            }
            StepOutcome::Reached => return (times, s.stats().clone()),
            StepOutcome::Stepped => unreachable!(),
        }
    }
}

/// Closed form: from 0.5 down to 0.25 takes ln 2/λ; every leg between the thresholds
/// (0.25 → 0.75 towards 1, 0.75 → 0.25 towards 0) takes ln 3/λ.
fn exact_times(until: f64) -> Vec<f64> {
    let mut t = vec![std::f64::consts::LN_2 / LAMBDA];
    loop {
        let next = t[t.len() - 1] + 3f64.ln() / LAMBDA;
        if next >= until {
            return t;
        }
        t.push(next);
    }
}

/// Tolerance 1e-8 relative: y at a threshold is off by up to ~10·rtol·0.75 (a global
/// error of some local tolerances), which shifts the switch by that over the slope
/// there, at least λ·0.25; the shift carries into every later switch, so the bound
/// grows with the switch count.
const RTOL: f64 = 1e-8;

fn assert_times(times: &[f64], what: &str) {
    let exact = exact_times(1.0);
    assert_eq!(times.len(), exact.len(), "{what}: number of switches");
    let per_leg = 10.0 * RTOL * 0.75 / (0.25 * LAMBDA);
    let mut worst = 0.0f64;
    for (k, (t, e)) in times.iter().zip(&exact).enumerate() {
        let bound = (k + 1) as f64 * per_leg;
        assert!(
            (t - e).abs() < bound,
            "{what}: switch {k} at {t}, exact {e}"
        );
        worst = worst.max((t - e).abs() / bound);
    }
    println!("{what}: largest switch-time error {worst:.3} of its bound");
}

#[test]
fn cheap_restart_keeps_the_switching_times_and_costs_less() {
    let (full_t, full) = run(false, false);
    let (cheap_t, cheap) = run(false, true);
    assert_times(&full_t, "full restart");
    assert_times(&cheap_t, "cheap restart");
    println!(
        "relay ODE, {} switches: full restart {} steps / {} Jacobians / {} LUs, \
         cheap {} / {} / {}",
        cheap_t.len(),
        full.steps,
        full.jacobian_evaluations,
        full.lu_factorizations,
        cheap.steps,
        cheap.jacobian_evaluations,
        cheap.lu_factorizations
    );
    assert!(
        cheap.steps < full.steps,
        "steps {} vs {}",
        cheap.steps,
        full.steps
    );
    assert!(
        cheap.jacobian_evaluations < full.jacobian_evaluations,
        "Jacobians {} vs {}",
        cheap.jacobian_evaluations,
        full.jacobian_evaluations
    );
}

#[test]
fn cheap_restart_solves_a_jumping_algebraic_unknown_again() {
    let (times, stats) = run(true, true);
    assert_times(&times, "DAE, cheap restart");
    let (_, full) = run(true, false);
    assert!(
        stats.steps < full.steps,
        "steps {} vs {}",
        stats.steps,
        full.steps
    );
}
