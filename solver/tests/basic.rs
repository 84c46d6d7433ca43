//! Problems with exact solutions, exact stop, dense output, roots, snapshot/restore.

use spindle_solver::*;

fn opts(rtol: f64, atol: f64) -> Options {
    Options {
        rtol,
        atol: Tolerance::Scalar(atol),
        ..Default::default()
    }
}

/// y' = −k y
struct Decay {
    k: f64,
    analytic: bool,
}
impl DaeSystem for Decay {
    fn size(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = -self.k * y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut dyn JacobianSink) -> bool {
        if self.analytic {
            jac.add(0, 0, -self.k);
        }
        self.analytic
    }
}

#[test]
fn exponential_decay_analytic_and_fd() {
    for analytic in [true, false] {
        let mut s = Bdf::new(Decay { k: 2.0, analytic }, 0.0, &[1.0], opts(1e-8, 1e-12)).unwrap();
        for &t in &[0.1, 0.5, 1.0, 3.0, 5.0] {
            assert_eq!(s.advance_to(t).unwrap(), StepOutcome::Reached);
            assert_eq!(s.t(), t);
            let exact = (-2.0 * t).exp();
            let e = (s.y()[0] - exact).abs() / exact;
            assert!(e < 2e-6, "t = {t}: rel err {e:e} (analytic {analytic})");
            assert!((s.yp()[0] + 2.0 * s.y()[0]).abs() < 1e-6 * exact.max(1e-3));
        }
        let st = s.stats();
        assert!(st.steps > 10 && st.steps < 400, "{st:?}");
        assert!(st.current_order >= 2, "order never raised: {st:?}");
    }
}

/// x'' = −ω² x as a first-order system
struct Oscillator {
    w: f64,
}
impl DaeSystem for Oscillator {
    fn size(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -self.w * self.w * y[0];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut dyn JacobianSink) -> bool {
        jac.add(0, 1, 1.0);
        jac.add(1, 0, -self.w * self.w);
        true
    }
}

#[test]
fn harmonic_oscillator_100_periods() {
    let w = 2.0 * std::f64::consts::PI;
    let mut s = Bdf::new(Oscillator { w }, 0.0, &[1.0, 0.0], opts(1e-10, 1e-10)).unwrap();
    assert_eq!(s.advance_to(100.0).unwrap(), StepOutcome::Reached);
    assert_eq!(s.t(), 100.0);
    // x(100) = cos(200π) = 1, v = 0
    let e = (s.y()[0] - 1.0).abs().max((s.y()[1] / w).abs());
    assert!(e < 1e-4, "phase/amplitude error {e:e}, y = {:?}", s.y());
    // dense output inside the last step matches the exact solution
    let h = s.stats().current_step;
    let tm = 100.0 - 0.5 * h;
    let mut y = [0.0; 2];
    s.interpolate(tm, &mut y).unwrap();
    assert!((y[0] - (w * tm).cos()).abs() < 1e-4, "{y:?}");
    assert_eq!(
        s.interpolate(99.0 - h, &mut y).unwrap_err().kind,
        SolverErrorKind::InvalidInput
    );
}

/// Semi-explicit index-1 DAE: y1' = −y1 + y2, 0 = y2 − sin(t); y1(0) = 1 and
/// y1 = (1 + 1/2)e^{−t} + (sin t − cos t)/2, y2 = sin t.
struct SemiExplicit;
impl DaeSystem for SemiExplicit {
    fn size(&self) -> usize {
        2
    }
    fn mass(&self) -> MassMatrix {
        MassMatrix::Diagonal(vec![1.0, 0.0])
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = -y[0] + y[1];
        f[1] = y[1] - t.sin();
    }
}

#[test]
fn semi_explicit_dae_known_solution() {
    // y2(0) deliberately inconsistent: consistent initialisation must fix it
    let mut s = Bdf::new(SemiExplicit, 0.0, &[1.0, 0.7], opts(1e-8, 1e-10)).unwrap();
    assert!(s.y()[1].abs() < 1e-12, "y2(0) = {}", s.y()[1]);
    assert!((s.yp()[0] - (-1.0)).abs() < 1e-10);
    assert!(
        (s.yp()[1] - 1.0).abs() < 1e-5,
        "y2'(0) = {} (consistent: from the differentiated constraint)",
        s.yp()[1]
    );
    for k in 1..=10 {
        let t = k as f64;
        s.advance_to(t).unwrap();
        let y1 = 1.5 * (-t).exp() + 0.5 * (t.sin() - t.cos());
        assert!(
            (s.y()[0] - y1).abs() < 1e-6,
            "t={t} y1={} exact {y1}",
            s.y()[0]
        );
        assert!((s.y()[1] - t.sin()).abs() < 1e-6);
    }
}

/// An algebraic unknown that moves at t0: y0' = 1 − y0, 0 = 2z − y0 − 50 sin t, so
/// y0 = 1 − e^{−t}, z = y0/2 + 25 sin t and, from the differentiated constraint,
/// z' = (y0' + 50 cos t)/2 (J_AA = 2, J_Ad = −1, ∂f_A/∂t = −50 cos t).
struct MovingAlgebraic;
impl DaeSystem for MovingAlgebraic {
    fn size(&self) -> usize {
        2
    }
    fn mass(&self) -> MassMatrix {
        MassMatrix::Diagonal(vec![1.0, 0.0])
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = 1.0 - y[0];
        f[1] = 2.0 * y[1] - y[0] - 50.0 * t.sin();
    }
}

#[test]
fn moving_algebraic_unknown_from_rest_and_after_reinit() {
    // default tolerances, as a model would use them: with y′_A = 0 this stopped at t = 0
    // with TooManyErrorTestFailures
    let exact = |t: f64| {
        let y0 = 1.0 - (-t).exp();
        [y0, y0 / 2.0 + 25.0 * t.sin()]
    };
    let zp = |t: f64| ((-t).exp() + 50.0 * t.cos()) / 2.0;
    let mut s = Bdf::new(MovingAlgebraic, 0.0, &[0.0, 0.0], Options::default()).unwrap();
    assert_eq!(s.yp()[0], 1.0);
    assert!(
        (s.yp()[1] - zp(0.0)).abs() < 1e-6 * zp(0.0),
        "z'(0) = {}",
        s.yp()[1]
    );
    assert_eq!(s.advance_to(1.0), Ok(StepOutcome::Reached));
    let e = exact(1.0);
    assert!(
        (s.y()[1] - e[1]).abs() < 1e-4 * e[1].abs(),
        "{:?} vs {e:?}",
        s.y()
    );
    let y = s.y().to_vec();
    s.reinit(1.0, &y).unwrap();
    assert!(
        (s.yp()[1] - zp(1.0)).abs() < 1e-5 * zp(1.0).abs(),
        "z'(1) = {}",
        s.yp()[1]
    );
    assert_eq!(s.advance_to(2.0), Ok(StepOutcome::Reached));
    let e = exact(2.0);
    assert!(
        (s.y()[1] - e[1]).abs() < 1e-4 * e[1].abs(),
        "{:?} vs {e:?}",
        s.y()
    );
}

#[test]
fn caller_supplied_initial_derivative_is_taken_as_given() {
    let yp0 = [-1.0, 0.25]; // y2'(0) deliberately not the true 1: used as given
    let mut s =
        Bdf::with_initial_derivative(SemiExplicit, 0.0, &[1.0, 0.0], &yp0, opts(1e-8, 1e-10))
            .unwrap();
    assert_eq!(s.y(), &[1.0, 0.0]);
    assert_eq!(s.yp(), &yp0);
    s.advance_to(1.0).unwrap();
    let y1 = 1.5 * (-1f64).exp() + 0.5 * (1f64.sin() - 1f64.cos());
    assert!((s.y()[0] - y1).abs() < 1e-6, "y1 = {} exact {y1}", s.y()[0]);
    assert!((s.y()[1] - 1f64.sin()).abs() < 1e-6);
    // a reinit computes y′ consistently again
    let y = s.y().to_vec();
    s.reinit(1.0, &y).unwrap();
    assert!(
        (s.yp()[1] - 1f64.cos()).abs() < 1e-5,
        "y2'(1) = {}",
        s.yp()[1]
    );
}

/// Falling ball: h'' = −g, root h = 0.
struct Ball;
impl DaeSystem for Ball {
    fn size(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = y[1];
        f[1] = -9.81;
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut dyn JacobianSink) -> bool {
        jac.add(0, 1, 1.0);
        true
    }
    fn root_count(&self) -> usize {
        1
    }
    fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
        g[0] = y[0];
    }
}

#[test]
fn bouncing_ball_impact_times() {
    let (g, e, h0) = (9.81f64, 0.8f64, 10.0f64);
    let mut o = opts(1e-10, 1e-10);
    o.root_tol = 1e-12;
    let mut s = Bdf::new(Ball, 0.0, &[h0, 0.0], o).unwrap();
    // analytic impact times
    let mut t_exact = (2.0 * h0 / g).sqrt();
    let mut v = g * t_exact;
    let mut impacts = 0;
    while impacts < 5 {
        match s.advance_to(20.0).unwrap() {
            StepOutcome::Root(ev) => {
                assert_eq!(ev.fired, vec![0]);
                assert_eq!(ev.directions, vec![-1]);
                assert_eq!(s.t(), ev.t);
                assert!(
                    (ev.t - t_exact).abs() < 1e-8,
                    "impact {impacts}: {} vs {t_exact}, diff {:e}",
                    ev.t,
                    ev.t - t_exact
                );
                eprintln!(
                    "impact {impacts}: t = {} (exact {t_exact}, diff {:e})",
                    ev.t,
                    ev.t - t_exact
                );
                let vy = s.y()[1];
                s.reinit(ev.t, &[0.0, -e * vy]).unwrap();
                v *= e;
                t_exact += 2.0 * v / g;
                impacts += 1;
            }
            other => panic!("expected a root, got {other:?}"),
        }
    }
}

#[test]
fn root_continue_without_reinit_reports_next_crossing() {
    struct O;
    impl DaeSystem for O {
        fn size(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
            f[0] = y[1];
            f[1] = -y[0];
        }
        fn root_count(&self) -> usize {
            2
        }
        fn roots(&mut self, _t: f64, y: &[f64], g: &mut [f64]) {
            g[0] = y[0];
            g[1] = y[1] - 0.5;
        }
    }
    let mut s = Bdf::new(O, 0.0, &[1.0, 0.0], opts(1e-10, 1e-10)).unwrap();
    let pi = std::f64::consts::PI;
    // y0 = cos t crosses 0 at π/2 (falling), 3π/2 (rising); y1 = −sin t crosses 0.5
    // rising at 7π/6 and falling at 11π/6
    let expect = [
        (pi / 2.0, 0, -1),
        (7.0 * pi / 6.0, 1, 1),
        (1.5 * pi, 0, 1),
        (11.0 * pi / 6.0, 1, -1),
    ];
    for (te, idx, dir) in expect {
        match s.advance_to(6.0).unwrap() {
            StepOutcome::Root(ev) => {
                assert!((ev.t - te).abs() < 1e-7, "{ev:?} vs {te}");
                assert_eq!(ev.fired, vec![idx]);
                assert_eq!(ev.directions, vec![dir]);
            }
            o => panic!("{o:?}"),
        }
    }
    assert_eq!(s.advance_to(6.0).unwrap(), StepOutcome::Reached);
}

#[test]
fn one_step_mode_never_passes_stop() {
    let mut s = Bdf::new(
        Decay {
            k: 1.0,
            analytic: true,
        },
        0.0,
        &[1.0],
        opts(1e-6, 1e-9),
    )
    .unwrap();
    let mut last = 0.0;
    let mut n = 0;
    loop {
        let r = s.step(0.37).unwrap();
        assert!(s.t() > last && s.t() <= 0.37);
        last = s.t();
        n += 1;
        if r == StepOutcome::Reached {
            assert_eq!(s.t(), 0.37);
            break;
        }
        assert_eq!(r, StepOutcome::Stepped);
        assert!(n < 1000);
    }
    assert!(n > 3);
}

#[test]
fn snapshot_restore_is_bit_identical() {
    let mk = || Bdf::new(Oscillator { w: 3.0 }, 0.0, &[1.0, 0.5], opts(1e-7, 1e-9)).unwrap();
    let mut a = mk();
    a.advance_to(1.3).unwrap();
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    let snap2: BdfSnapshot = serde_json::from_str(&json).unwrap();
    assert_eq!(snap, snap2);
    a.advance_to(7.0).unwrap();
    let mut b = mk();
    b.restore(&snap2).unwrap();
    assert_eq!(b.t(), 1.3);
    b.advance_to(7.0).unwrap();
    assert_eq!(a.y(), b.y());
    assert_eq!(a.yp(), b.yp());
    assert_eq!(a.stats(), b.stats());
    // restoring into a different system is refused
    let mut c = Bdf::new(
        Decay {
            k: 1.0,
            analytic: true,
        },
        0.0,
        &[1.0],
        Options::default(),
    )
    .unwrap();
    assert_eq!(
        c.restore(&snap).unwrap_err().kind,
        SolverErrorKind::InvalidInput
    );
}
