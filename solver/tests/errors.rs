//! Every error kind is returned (never panicked), with the time it happened.

use spindle_solver::*;

fn kind<T: std::fmt::Debug>(r: Result<T, SolverError>) -> SolverError {
    match r {
        Ok(v) => panic!("expected an error, got {v:?}"),
        Err(e) => {
            assert!(!e.message.is_empty());
            assert!(!e.to_string().is_empty());
            e
        }
    }
}

/// y′ = a(t, y) given as a closure, with optional Jacobian value
struct Scalar<F: FnMut(f64, f64) -> f64> {
    f: F,
    jac: Option<f64>,
    mass: MassMatrix,
}
impl<F: FnMut(f64, f64) -> f64> DaeSystem for Scalar<F> {
    fn size(&self) -> usize {
        1
    }
    fn mass(&self) -> MassMatrix {
        self.mass.clone()
    }
    fn rhs(&mut self, t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = (self.f)(t, y[0]);
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut dyn JacobianSink) -> bool {
        if let Some(v) = self.jac {
            j.add(0, 0, v);
        }
        self.jac.is_some()
    }
}

fn sys<F: FnMut(f64, f64) -> f64>(f: F) -> Scalar<F> {
    Scalar {
        f,
        jac: None,
        mass: MassMatrix::Identity,
    }
}

#[test]
fn step_too_small() {
    // at t = 1e10 round-off forbids steps below ~2e-4, the problem asks for 1e-9
    let o = Options {
        h0: Some(1e-9),
        ..Default::default()
    };
    let mut s = Bdf::new(sys(|_, y| -y), 1e10, &[1.0], o).unwrap();
    let e = kind(s.advance_to(1e10 + 1.0));
    assert_eq!(e.kind, SolverErrorKind::StepTooSmall);
    assert_eq!(e.t, 1e10);
}

#[test]
fn too_many_error_test_failures() {
    let o = Options {
        h0: Some(1e6),
        ..Default::default()
    };
    let mut s = Bdf::new(sys(|t, _| 1e8 * t.cos()), 0.0, &[0.0], o).unwrap();
    let e = kind(s.advance_to(1e7));
    assert_eq!(e.kind, SolverErrorKind::TooManyErrorTestFailures);
    assert_eq!(s.stats().error_test_failures, 10);
}

#[test]
fn too_many_newton_failures() {
    // true ∂f/∂y = −1e12, the system claims 0: Newton degenerates to a fixed-point
    // iteration that diverges for every h above 1e-12
    let o = Options {
        h0: Some(1.0),
        ..Default::default()
    };
    let sys = Scalar {
        f: |_, y| -1e12 * y,
        jac: Some(0.0),
        mass: MassMatrix::Identity,
    };
    let mut s = Bdf::new(sys, 0.0, &[1.0], o).unwrap();
    let e = kind(s.advance_to(10.0));
    assert_eq!(e.kind, SolverErrorKind::TooManyNewtonFailures);
    assert!(s.stats().newton_failures >= 10);
}

#[test]
fn non_finite_f() {
    // NaN at the start
    let e = kind(Bdf::new(
        sys(|_, _| f64::NAN),
        0.0,
        &[1.0],
        Options::default(),
    ));
    assert_eq!(e.kind, SolverErrorKind::NonFinite);
    // Inf from t = 1 on: every retry fails, reported as NonFinite at t ≈ 1
    let mut s = Bdf::new(
        sys(|t, y| if t > 1.0 { f64::INFINITY } else { -y }),
        0.0,
        &[1.0],
        Options::default(),
    )
    .unwrap();
    let e = kind(s.advance_to(2.0));
    assert_eq!(e.kind, SolverErrorKind::NonFinite);
    assert!(e.t <= 1.0 && e.t > 0.9, "{e:?}");
    assert!(s.t() <= 1.0);
    assert!(s.y()[0].is_finite());
}

#[test]
fn singular_iteration_matrix() {
    // 0·y′ = 0·y: G = cj·0 − 0 is singular at every step size
    let o = Options {
        consistent_init: false,
        ..Default::default()
    };
    let sys = Scalar {
        f: |_, _| 0.0,
        jac: Some(0.0),
        mass: MassMatrix::Diagonal(vec![0.0]),
    };
    let mut s = Bdf::new(sys, 0.0, &[1.0], o).unwrap();
    assert_eq!(
        kind(s.advance_to(1.0)).kind,
        SolverErrorKind::SingularMatrix
    );
}

#[test]
fn initialisation_failed() {
    // 0 = y² + 1 has no real solution
    let sys = Scalar {
        f: |_, y| y * y + 1.0,
        jac: None,
        mass: MassMatrix::Diagonal(vec![0.0]),
    };
    let e = kind(Bdf::new(sys, 0.0, &[0.5], Options::default()));
    assert_eq!(e.kind, SolverErrorKind::InitialisationFailed);
}

#[test]
fn max_steps_reached() {
    let o = Options {
        max_steps: 10,
        ..Default::default()
    };
    let mut s = Bdf::new(sys(|t, _| (10.0 * t).cos()), 0.0, &[0.0], o).unwrap();
    let e = kind(s.advance_to(100.0));
    assert_eq!(e.kind, SolverErrorKind::MaxStepsReached);
    assert!(s.t() > 0.0 && s.t() < 100.0);
    // the solver is still usable: continue in chunks
    while s.t() < 1.0 {
        let _ = s.advance_to(1.0);
    }
    assert_eq!(s.t(), 1.0);
    assert!((s.y()[0] - 10f64.sin() / 10.0).abs() < 1e-4);
}

#[test]
fn invalid_inputs() {
    use SolverErrorKind::InvalidInput;
    let ok = || sys(|_, y: f64| -y);
    let e = kind(Bdf::new(ok(), 0.0, &[f64::NAN], Options::default()));
    assert_eq!(e.kind, InvalidInput);
    assert_eq!(
        kind(Bdf::new(ok(), 0.0, &[1.0, 2.0], Options::default())).kind,
        InvalidInput
    );
    assert_eq!(
        kind(Bdf::new(ok(), f64::INFINITY, &[1.0], Options::default())).kind,
        InvalidInput
    );
    for yp0 in [&[f64::NAN][..], &[1.0, 2.0][..], &[][..]] {
        let e = kind(Bdf::with_initial_derivative(
            ok(),
            0.0,
            &[1.0],
            yp0,
            Options::default(),
        ));
        assert_eq!(e.kind, InvalidInput, "yp0 = {yp0:?}: {e:?}");
    }
    let bad_opts = [
        Options {
            rtol: -1.0,
            ..Default::default()
        },
        Options {
            rtol: f64::NAN,
            ..Default::default()
        },
        Options {
            atol: Tolerance::Vector(vec![1.0, 1.0]),
            ..Default::default()
        },
        Options {
            atol: Tolerance::Scalar(-1.0),
            ..Default::default()
        },
        Options {
            rtol: 0.0,
            atol: Tolerance::Scalar(0.0),
            ..Default::default()
        },
        Options {
            max_order: 0,
            ..Default::default()
        },
        Options {
            max_order: 6,
            ..Default::default()
        },
        Options {
            h0: Some(0.0),
            ..Default::default()
        },
        Options {
            h_max: -1.0,
            ..Default::default()
        },
        Options {
            max_steps: 0,
            ..Default::default()
        },
    ];
    for o in bad_opts {
        assert_eq!(
            kind(Bdf::new(ok(), 0.0, &[1.0], o.clone())).kind,
            InvalidInput,
            "{o:?}"
        );
    }
    // mass matrix of the wrong size / out of range
    let m = Scalar {
        f: |_, y| -y,
        jac: None,
        mass: MassMatrix::Diagonal(vec![1.0, 1.0]),
    };
    assert_eq!(
        kind(Bdf::new(m, 0.0, &[1.0], Options::default())).kind,
        InvalidInput
    );
    let m = Scalar {
        f: |_, y| -y,
        jac: None,
        mass: MassMatrix::Sparse(vec![(0, 3, 1.0)]),
    };
    assert_eq!(
        kind(Bdf::new(m, 0.0, &[1.0], Options::default())).kind,
        InvalidInput
    );
    // time going backwards, NaN targets, bad interpolation, bad reinit
    let mut s = Bdf::new(ok(), 0.0, &[1.0], Options::default()).unwrap();
    s.advance_to(1.0).unwrap();
    assert_eq!(kind(s.advance_to(0.5)).kind, InvalidInput);
    assert_eq!(kind(s.step(f64::NAN)).kind, InvalidInput);
    let mut y = [0.0];
    assert_eq!(kind(s.interpolate(5.0, &mut y)).kind, InvalidInput);
    assert_eq!(kind(s.interpolate(1.0, &mut [0.0, 0.0])).kind, InvalidInput);
    assert_eq!(kind(s.reinit(1.0, &[f64::INFINITY])).kind, InvalidInput);
    assert_eq!(kind(s.reinit(1.0, &[])).kind, InvalidInput);
    // still usable after all that
    assert_eq!(s.advance_to(2.0).unwrap(), StepOutcome::Reached);
    assert!((s.y()[0] - (-2.0f64).exp()).abs() < 1e-4);
}

/// A Jacobian entry outside the declared sparsity is an error of the system, reported.
struct Liar;
impl DaeSystem for Liar {
    fn size(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
        f[0] = -y[0] + y[1];
        f[1] = -y[1];
    }
    fn jacobian(&mut self, _t: f64, _y: &[f64], j: &mut dyn JacobianSink) -> bool {
        j.add(0, 0, -1.0);
        j.add(0, 1, 1.0);
        j.add(1, 1, -1.0);
        true
    }
    fn sparsity(&self) -> Option<SparsityPattern> {
        Some(SparsityPattern {
            n: 2,
            entries: vec![(0, 0), (1, 1)],
        })
    }
}

#[test]
fn jacobian_outside_declared_sparsity() {
    let o = Options {
        linear_solver: LinearSolverChoice::Sparse,
        ..Default::default()
    };
    let mut s = Bdf::new(Liar, 0.0, &[1.0, 1.0], o).unwrap();
    assert_eq!(kind(s.advance_to(1.0)).kind, SolverErrorKind::InvalidInput);
}

struct Empty;
impl DaeSystem for Empty {
    fn size(&self) -> usize {
        0
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], _f: &mut [f64]) {}
}

#[test]
fn empty_system_just_moves_time() {
    let mut s = Bdf::new(Empty, 0.0, &[], Options::default()).unwrap();
    assert_eq!(s.advance_to(3.0).unwrap(), StepOutcome::Reached);
    assert_eq!(s.t(), 3.0);
    assert!(s.y().is_empty());
    let snap = s.snapshot();
    s.restore(&snap).unwrap();
    s.reinit(4.0, &[]).unwrap();
    assert_eq!(s.t(), 4.0);
}

#[test]
fn singular_sparse_iteration_matrix_is_an_error() {
    // 0 = y1 − y2, 0 = y1 − y2: structurally fine, numerically singular
    struct Sing;
    impl DaeSystem for Sing {
        fn size(&self) -> usize {
            2
        }
        fn mass(&self) -> MassMatrix {
            MassMatrix::Diagonal(vec![0.0, 0.0])
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
            f[0] = y[0] - y[1];
            f[1] = y[0] - y[1];
        }
        fn sparsity(&self) -> Option<SparsityPattern> {
            Some(SparsityPattern {
                n: 2,
                entries: vec![(0, 0), (0, 1), (1, 0), (1, 1)],
            })
        }
    }
    for choice in [LinearSolverChoice::Sparse, LinearSolverChoice::Dense] {
        let o = Options {
            linear_solver: choice,
            ..Default::default()
        };
        let e = kind(Bdf::new(Sing, 0.0, &[1.0, 1.0], o.clone()));
        assert_eq!(e.kind, SolverErrorKind::InitialisationFailed, "{choice:?}");
        let o = Options {
            consistent_init: false,
            ..o
        };
        let mut s = Bdf::new(Sing, 0.0, &[1.0, 1.0], o).unwrap();
        let e = kind(s.advance_to(1.0));
        assert!(
            matches!(
                e.kind,
                SolverErrorKind::SingularMatrix | SolverErrorKind::TooManyNewtonFailures
            ),
            "{choice:?}: {e:?}"
        );
    }
}

#[test]
fn huge_dense_system_is_refused_not_allocated() {
    struct Big;
    impl DaeSystem for Big {
        fn size(&self) -> usize {
            1_000_000
        }
        fn rhs(&mut self, _t: f64, y: &[f64], f: &mut [f64]) {
            f.copy_from_slice(y);
        }
    }
    let y0 = vec![0.0; 1_000_000];
    let e = kind(Bdf::new(Big, 0.0, &y0, Options::default()));
    assert_eq!(e.kind, SolverErrorKind::InvalidInput);
    assert!(e.message.contains("sparsity"), "{}", e.message);
}
