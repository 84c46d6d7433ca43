//! SUNDIALS IDA (dense direct solver) on the IVP test set, through the C harness
//! `sundials/testset_ida.c`. The problem stays in Rust: IDA calls back for `f(t, y)` and
//! the analytic `∂f/∂y`, so both integrators pay the same for the model and the rows
//! compare the integrators alone.

use crate::problems::Problem;
use spindle_solver::DaeSystem;

/// What one IDA solve returns: y(t_end), its counts and the median wall time.
pub struct IdaRun {
    pub y: Vec<f64>,
    pub steps: usize,
    pub jac: usize,
    pub lu: usize,
    pub fevals: usize,
    pub seconds: f64,
}

#[cfg(have_ida)]
mod ffi {
    use spindle_solver::{DaeSystem, JacobianSink, MassMatrix};
    use std::ffi::{c_int, c_long, c_void};

    type Rhs = unsafe extern "C" fn(*mut c_void, f64, *const f64, *mut f64);
    type Jac = unsafe extern "C" fn(*mut c_void, f64, *const f64, *mut f64);

    extern "C" {
        fn testset_ida_solve(
            n: c_long,
            y0: *const f64,
            yp0: *const f64,
            nnz: c_long,
            mrow: *const c_long,
            mcol: *const c_long,
            mval: *const f64,
            t_end: f64,
            rtol: f64,
            atol: *const f64,
            rhs: Rhs,
            jac: Option<Jac>,
            problem: *mut c_void,
            y_out: *mut f64,
            stats: *mut c_long,
        ) -> c_int;
    }

    /// The system as IDA's callbacks see it, with the CSC pattern of its Jacobian for the
    /// sparse harness.
    struct Callee<S> {
        sys: S,
        n: usize,
        csc: Option<Csc>,
    }

    /// # Safety
    /// `problem` is the `Callee<S>` that `solve` or `solve_sparse` passed; `y` and `f`
    /// hold `n` values.
    unsafe extern "C" fn rhs<S: DaeSystem>(
        problem: *mut c_void,
        t: f64,
        y: *const f64,
        f: *mut f64,
    ) {
        // SAFETY: IDA hands back the pointer `solve` gave it, alive for the whole solve,
        // and vectors of the length it was created with.
        let c = unsafe { &mut *(problem as *mut Callee<S>) };
        // SAFETY: y and f are IDA's vectors of length n.
        let (y, f) = unsafe {
            (
                std::slice::from_raw_parts(y, c.n),
                std::slice::from_raw_parts_mut(f, c.n),
            )
        };
        c.sys.rhs(t, y, f);
    }

    struct DenseColumnMajor<'a> {
        a: &'a mut [f64],
        n: usize,
    }
    impl JacobianSink for DenseColumnMajor<'_> {
        fn add(&mut self, row: usize, col: usize, value: f64) {
            self.a[col * self.n + row] += value;
        }
    }

    /// # Safety
    /// As [`rhs`]; `jac` holds `n × n` values.
    unsafe extern "C" fn jac<S: DaeSystem>(
        problem: *mut c_void,
        t: f64,
        y: *const f64,
        jac: *mut f64,
    ) {
        // SAFETY: as in `rhs`; IDA's dense matrix stores n·n contiguous values.
        let c = unsafe { &mut *(problem as *mut Callee<S>) };
        let n = c.n;
        // SAFETY: y holds n values and the dense matrix n·n contiguous ones.
        let (y, a) = unsafe {
            (
                std::slice::from_raw_parts(y, n),
                std::slice::from_raw_parts_mut(jac, n * n),
            )
        };
        a.fill(0.0);
        let analytic = c.sys.jacobian(t, y, &mut DenseColumnMajor { a, n });
        assert!(analytic, "the Jacobian was analytic at the first call");
    }

    fn mass_entries(m: MassMatrix, n: usize) -> Vec<(usize, usize, f64)> {
        match m {
            MassMatrix::Identity => (0..n).map(|i| (i, i, 1.0)).collect(),
            MassMatrix::Diagonal(d) => d.into_iter().enumerate().map(|(i, v)| (i, i, v)).collect(),
            MassMatrix::Sparse(e) => e,
        }
    }

    extern "C" {
        fn sparse_ida_solve(
            n: c_long,
            nnz: c_long,
            colptr: *const c_long,
            rowidx: *const c_long,
            diag: *const c_long,
            y0: *const f64,
            t_end: f64,
            rtol: f64,
            atol: f64,
            rhs: Rhs,
            jac: Jac,
            problem: *mut c_void,
            y_out: *mut f64,
            stats: *mut c_long,
        ) -> c_int;
    }

    /// The pattern of ∂f/∂y with the diagonal, column-compressed, rows ascending.
    struct Csc {
        colptr: Vec<c_long>,
        rowidx: Vec<c_long>,
        diag: Vec<c_long>,
    }

    impl Csc {
        fn new(n: usize, mut entries: Vec<(usize, usize)>) -> Csc {
            entries.extend((0..n).map(|i| (i, i)));
            entries.sort_unstable_by_key(|&(r, c)| (c, r));
            entries.dedup();
            let mut colptr = vec![0 as c_long; n + 1];
            for &(_, c) in &entries {
                colptr[c + 1] += 1;
            }
            for j in 0..n {
                colptr[j + 1] += colptr[j];
            }
            let rowidx: Vec<c_long> = entries.iter().map(|&(r, _)| r as c_long).collect();
            let diag = (0..n)
                .map(|j| Csc::position(&colptr, &rowidx, j, j) as c_long)
                .collect();
            Csc {
                colptr,
                rowidx,
                diag,
            }
        }

        fn position(colptr: &[c_long], rowidx: &[c_long], row: usize, col: usize) -> usize {
            let (lo, hi) = (colptr[col] as usize, colptr[col + 1] as usize);
            lo + rowidx[lo..hi]
                .binary_search(&(row as c_long))
                .expect("the entry is in the pattern")
        }
    }

    /// Values of ∂f/∂y written into their CSC positions.
    struct CscValues<'a> {
        csc: &'a Csc,
        values: &'a mut [f64],
    }
    impl JacobianSink for CscValues<'_> {
        fn add(&mut self, row: usize, col: usize, value: f64) {
            self.values[Csc::position(&self.csc.colptr, &self.csc.rowidx, row, col)] += value;
        }
    }

    /// # Safety
    /// As [`rhs`]; `values` holds the pattern's nnz values.
    unsafe extern "C" fn sparse_jac<S: DaeSystem>(
        problem: *mut c_void,
        t: f64,
        y: *const f64,
        values: *mut f64,
    ) {
        // SAFETY: as in `rhs`; the harness passes the matrix's nnz data array.
        let c = unsafe { &mut *(problem as *mut Callee<S>) };
        let csc = c
            .csc
            .as_ref()
            .expect("the sparse harness is given the pattern");
        let nnz = csc.rowidx.len();
        // SAFETY: IDA's y holds n values and the CSC matrix's data array nnz, the
        // pattern it was created with.
        let (y, values) = unsafe {
            (
                std::slice::from_raw_parts(y, c.n),
                std::slice::from_raw_parts_mut(values, nnz),
            )
        };
        values.fill(0.0);
        let analytic = c.sys.jacobian(t, y, &mut CscValues { csc, values });
        assert!(analytic, "the large problems have analytic Jacobians");
    }

    /// One IDA + KLU solve of the ODE y′ = f(t, y) from y0 (y′0 = f(0, y0)) to `t_end`,
    /// with the system's analytic sparse Jacobian; the counts are steps, f evaluations,
    /// Jacobians, LUs.
    pub fn solve_sparse<S: DaeSystem>(
        sys: S,
        y0: &[f64],
        t_end: f64,
        rtol: f64,
        atol: f64,
    ) -> Result<Solved, String> {
        let n = sys.size();
        let pattern = sys
            .sparsity()
            .ok_or("the system declares no sparsity pattern")?;
        let csc = Csc::new(n, pattern.entries);
        let mut callee = Callee {
            sys,
            n,
            csc: Some(csc),
        };
        let mut y = vec![0.0; n];
        let mut stats = [0 as c_long; 6];
        let c = callee.csc.as_ref().expect("set above");
        let (colptr, rowidx, diag, nnz) = (
            c.colptr.as_ptr(),
            c.rowidx.as_ptr(),
            c.diag.as_ptr(),
            c.rowidx.len(),
        );
        // SAFETY: the pattern arrays have n + 1, nnz and n entries; y0 and y hold n values
        // and stats 6; `callee` outlives the call and the harness touches it only through
        // the callbacks, which do not move the pattern.
        let flag = unsafe {
            sparse_ida_solve(
                n as c_long,
                nnz as c_long,
                colptr,
                rowidx,
                diag,
                y0.as_ptr(),
                t_end,
                rtol,
                atol,
                rhs::<S>,
                sparse_jac::<S>,
                &mut callee as *mut Callee<S> as *mut c_void,
                y.as_mut_ptr(),
                stats.as_mut_ptr(),
            )
        };
        if flag != 0 {
            return Err(format!("IDA + KLU failed with flag {flag}"));
        }
        Ok(Solved { y, stats })
    }

    pub struct Solved {
        pub y: Vec<f64>,
        pub stats: [c_long; 6],
    }

    /// One complete IDA solve from (y0, y′0) at t = 0 to `t_end`.
    pub fn solve<S: DaeSystem>(
        mut sys: S,
        y0: &[f64],
        yp0: &[f64],
        t_end: f64,
        rtol: f64,
        atol: &[f64],
    ) -> Result<Solved, String> {
        let n = sys.size();
        let entries = mass_entries(sys.mass(), n);
        let mrow: Vec<c_long> = entries.iter().map(|e| e.0 as c_long).collect();
        let mcol: Vec<c_long> = entries.iter().map(|e| e.1 as c_long).collect();
        let mval: Vec<f64> = entries.iter().map(|e| e.2).collect();
        let mut probe = vec![0.0; n * n];
        let analytic = sys.jacobian(0.0, y0, &mut DenseColumnMajor { a: &mut probe, n });
        let mut callee = Callee { sys, n, csc: None };
        let mut y = vec![0.0; n];
        let mut stats = [0 as c_long; 6];
        // SAFETY: every pointer refers to a live buffer of the length the harness reads
        // (n, nnz, or 6 for the counts); `callee` outlives the call and is only touched
        // through the callbacks during it.
        let flag = unsafe {
            testset_ida_solve(
                n as c_long,
                y0.as_ptr(),
                yp0.as_ptr(),
                entries.len() as c_long,
                mrow.as_ptr(),
                mcol.as_ptr(),
                mval.as_ptr(),
                t_end,
                rtol,
                atol.as_ptr(),
                rhs::<S>,
                analytic.then_some(jac::<S> as Jac),
                &mut callee as *mut Callee<S> as *mut c_void,
                y.as_mut_ptr(),
                stats.as_mut_ptr(),
            )
        };
        if flag != 0 {
            return Err(format!("IDA failed with flag {flag}"));
        }
        Ok(Solved { y, stats })
    }
}

/// The test-set problem solved by IDA `reps` times (median time), or why it cannot be.
#[cfg(have_ida)]
pub fn run<S: DaeSystem>(
    mk: &dyn Fn() -> S,
    p: &Problem,
    rtol: f64,
    reps: usize,
) -> Result<IdaRun, String> {
    use std::time::Instant;
    let yp0 = match &p.yp0 {
        Some(v) => v.clone(),
        None => {
            let mut sys = mk();
            let mut f = vec![0.0; p.y0.len()];
            sys.rhs(0.0, &p.y0, &mut f);
            f
        }
    };
    let atol = p.atol(rtol);
    let mut times = Vec::with_capacity(reps);
    let mut last = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let s = ffi::solve(mk(), &p.y0, &yp0, p.t_end, rtol, &atol)?;
        times.push(t0.elapsed().as_secs_f64());
        last = Some(s);
    }
    let s = last.expect("at least one repetition");
    Ok(IdaRun {
        y: s.y,
        steps: s.stats[0] as usize,
        jac: s.stats[1] as usize,
        lu: s.stats[2] as usize,
        fevals: s.stats[3] as usize,
        seconds: crate::median(times),
    })
}

/// y(t_end) and the counts (steps, f evaluations, Jacobians, LUs) of one IDA + KLU solve
/// of a sparse ODE.
#[cfg(have_ida)]
pub fn solve_sparse<S: DaeSystem>(
    sys: S,
    y0: &[f64],
    t_end: f64,
    rtol: f64,
    atol: f64,
) -> Result<(Vec<f64>, [usize; 4]), String> {
    let s = ffi::solve_sparse(sys, y0, t_end, rtol, atol)?;
    Ok((s.y, [0, 1, 2, 3].map(|k| s.stats[k] as usize)))
}

#[cfg(not(have_ida))]
pub fn solve_sparse<S: DaeSystem>(
    _sys: S,
    _y0: &[f64],
    _t_end: f64,
    _rtol: f64,
    _atol: f64,
) -> Result<(Vec<f64>, [usize; 4]), String> {
    Err("built without SUNDIALS (see solver/compare/README.md)".into())
}

#[cfg(not(have_ida))]
pub fn run<S: DaeSystem>(
    _mk: &dyn Fn() -> S,
    _p: &Problem,
    _rtol: f64,
    _reps: usize,
) -> Result<IdaRun, String> {
    Err("built without SUNDIALS (see solver/compare/README.md)".into())
}
