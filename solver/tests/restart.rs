//! Snapshots in the middle of event handling, reinit after changing a parameter,
//! interpolation of y′, one-step mode with roots.

use spindle_solver::*;

/// Damped oscillator with a switchable forcing level and a root at x = level.
#[derive(Clone)]
struct Forced {
    force: f64,
}
impl DaeSystem for Forced {
    fn size(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -4.0 * y[0] - 0.2 * y[1] + self.force;
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut dyn JacobianSink) -> bool {
        j.add(0, 1, 1.0);
        j.add(1, 0, -4.0);
        j.add(1, 1, -0.2);
        true
    }
    fn root_count(&self) -> usize {
        1
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0] - 0.5;
    }
}

fn opts() -> Options {
    Options {
        rtol: 1e-8,
        atol: Tolerance::Scalar(1e-10),
        ..Default::default()
    }
}

/// Runs to t = 20, flipping the force at every root; returns event times and final y.
fn run_from(s: &mut Bdf<Forced>, events: &mut Vec<f64>) -> Vec<f64> {
    loop {
        match s.advance_to(20.0).unwrap() {
            StepOutcome::Root(ev) => {
                events.push(ev.t);
                s.system_mut().force = if s.system().force > 0.0 { 0.0 } else { 3.0 };
                let y = s.y().to_vec();
                s.reinit(ev.t, &y).unwrap();
            }
            StepOutcome::Reached => return s.y().to_vec(),
            StepOutcome::Stepped => unreachable!(),
        }
    }
}

#[test]
fn reinit_after_parameter_change_and_snapshot_mid_run() {
    let mut a = Bdf::new(Forced { force: 3.0 }, 0.0, &[0.0, 0.0], opts()).unwrap();
    // first event, then snapshot right after its reinit
    let ev = match a.advance_to(20.0).unwrap() {
        StepOutcome::Root(ev) => ev,
        o => panic!("{o:?}"),
    };
    assert_eq!(ev.directions, vec![1]);
    a.system_mut().force = 0.0;
    let y = a.y().to_vec();
    a.reinit(ev.t, &y).unwrap();
    assert_eq!(a.stats().current_order, 1);
    let snap = a.snapshot();
    let sys_at_snap = a.system().clone();
    let mut ev_a = vec![ev.t];
    let ya = run_from(&mut a, &mut ev_a);
    assert!(ev_a.len() >= 3, "{ev_a:?}");
    // a second solver restored from the snapshot repeats the rest bit for bit
    let mut b = Bdf::new(sys_at_snap, 0.0, &[0.0, 0.0], opts()).unwrap();
    b.restore(&snap).unwrap();
    let mut ev_b = vec![ev.t];
    let yb = run_from(&mut b, &mut ev_b);
    assert_eq!(ev_a, ev_b);
    assert_eq!(ya, yb);
    assert_eq!(a.stats(), b.stats());
}

#[test]
fn snapshot_just_after_a_root_does_not_refire() {
    let mut a = Bdf::new(Forced { force: 3.0 }, 0.0, &[0.0, 0.0], opts()).unwrap();
    let t1 = match a.advance_to(20.0).unwrap() {
        StepOutcome::Root(ev) => ev.t,
        o => panic!("{o:?}"),
    };
    let snap = a.snapshot();
    // continue without reinit: the next event is the downward crossing
    let next = |s: &mut Bdf<Forced>| match s.advance_to(20.0).unwrap() {
        StepOutcome::Root(ev) => (ev.t, ev.directions[0]),
        o => panic!("{o:?}"),
    };
    let (t2, d2) = next(&mut a);
    assert!(t2 > t1 + 0.1 && d2 == -1, "{t1} {t2} {d2}");
    let mut b = Bdf::new(Forced { force: 3.0 }, 0.0, &[0.0, 0.0], opts()).unwrap();
    b.restore(&snap).unwrap();
    assert_eq!(next(&mut b), (t2, d2));
}

#[test]
fn interpolated_derivative_matches_exact() {
    // y = sin t
    struct Sin;
    impl DaeSystem for Sin {
        fn size(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
            f[0] = y[1];
            f[1] = -y[0];
        }
    }
    let mut s = Bdf::new(Sin, 0.0, &[0.0, 1.0], opts()).unwrap();
    let mut checked = 0;
    while s.t() < 5.0 {
        let t_prev = s.t();
        s.step(5.0).unwrap();
        let tm = 0.5 * (t_prev + s.t());
        let (mut y, mut yp) = ([0.0; 2], [0.0; 2]);
        s.interpolate_with_derivative(tm, &mut y, &mut yp).unwrap();
        if s.stats().steps > 10 {
            assert!((y[0] - tm.sin()).abs() < 1e-6, "t {tm}");
            assert!(
                (yp[0] - tm.cos()).abs() < 1e-5,
                "t {tm}: {} vs {}",
                yp[0],
                tm.cos()
            );
            checked += 1;
        }
    }
    assert!(checked > 10);
    assert_eq!(s.t(), 5.0);
}

#[test]
fn one_step_mode_reports_roots_at_the_root() {
    let mut s = Bdf::new(Forced { force: 3.0 }, 0.0, &[0.0, 0.0], opts()).unwrap();
    let mut roots = 0;
    loop {
        match s.step(6.0).unwrap() {
            StepOutcome::Stepped => {}
            StepOutcome::Root(ev) => {
                assert_eq!(s.t(), ev.t);
                assert!((s.y()[0] - 0.5).abs() < 1e-7, "x at root {}", s.y()[0]);
                roots += 1;
            }
            StepOutcome::Reached => break,
        }
    }
    assert!(roots >= 2);
    assert_eq!(s.t(), 6.0);
}
