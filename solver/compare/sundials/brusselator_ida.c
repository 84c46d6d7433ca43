/*
 * The 1-D Brusselator (Hairer & Wanner's BRUSS) solved by SUNDIALS IDA with the KLU
 * sparse direct solver and the analytic sparse Jacobian, for the large-system benchmark
 * of the compare crate (`--large`).
 *
 * Equations (N interior points, x_i = i/(N+1), c = alpha (N+1)^2, unknowns interleaved
 * as y[2i] = u_i, y[2i+1] = v_i, boundary values u = 1, v = 3):
 *   u_i' = 1 + u_i^2 v_i - 4 u_i + c (u_{i-1} - 2 u_i + u_{i+1})
 *   v_i' = 3 u_i - u_i^2 v_i     + c (v_{i-1} - 2 v_i + v_{i+1})
 * written for IDA as the residual F(t, y, y') = y' - f(y), so the iteration matrix is
 * dF/dy + cj dF/dy' = cj I - df/dy.
 */
#include <ida/ida.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_sparse.h>

typedef struct {
  long n;
  double c;
} Bruss;

static void bruss_rhs(const Bruss *p, const double *y, double *f) {
  const long n = p->n;
  const double c = p->c;
  for (long i = 0; i < n; i++) {
    const double u = y[2 * i], v = y[2 * i + 1];
    const double ul = i == 0 ? 1.0 : y[2 * i - 2];
    const double vl = i == 0 ? 3.0 : y[2 * i - 1];
    const double ur = i + 1 == n ? 1.0 : y[2 * i + 2];
    const double vr = i + 1 == n ? 3.0 : y[2 * i + 3];
    f[2 * i] = 1.0 + u * u * v - 4.0 * u + c * (ul - 2.0 * u + ur);
    f[2 * i + 1] = 3.0 * u - u * u * v + c * (vl - 2.0 * v + vr);
  }
}

static int residual(realtype t, N_Vector yy, N_Vector yp, N_Vector rr, void *data) {
  (void)t;
  const Bruss *p = data;
  double *r = N_VGetArrayPointer(rr);
  const double *d = N_VGetArrayPointer(yp);
  bruss_rhs(p, N_VGetArrayPointer(yy), r);
  for (long k = 0; k < 2 * p->n; k++) r[k] = d[k] - r[k];
  return 0;
}

/* Column-compressed cj I - df/dy. Column 2i (u_i) holds rows 2i-2, 2i, 2i+1, 2i+2;
 * column 2i+1 (v_i) holds rows 2i-1, 2i, 2i+1, 2i+3 (rows ascending). */
static int jacobian(realtype t, realtype cj, N_Vector yy, N_Vector yp, N_Vector rr,
                    SUNMatrix jac, void *data, N_Vector t1, N_Vector t2, N_Vector t3) {
  (void)t, (void)yp, (void)rr, (void)t1, (void)t2, (void)t3;
  const Bruss *p = data;
  const long n = p->n;
  const double c = p->c;
  const double *y = N_VGetArrayPointer(yy);
  sunindextype *colptr = SM_INDEXPTRS_S(jac);
  sunindextype *rowidx = SM_INDEXVALS_S(jac);
  double *val = SM_DATA_S(jac);
  sunindextype k = 0;
  for (long i = 0; i < n; i++) {
    const long a = 2 * i, b = 2 * i + 1;
    const double u = y[a], v = y[b];
    colptr[a] = k;
    if (i > 0) rowidx[k] = a - 2, val[k++] = -c;
    rowidx[k] = a, val[k++] = cj - (2.0 * u * v - 4.0 - 2.0 * c);
    rowidx[k] = b, val[k++] = -(3.0 - 2.0 * u * v);
    if (i + 1 < n) rowidx[k] = a + 2, val[k++] = -c;
    colptr[b] = k;
    if (i > 0) rowidx[k] = b - 2, val[k++] = -c;
    rowidx[k] = a, val[k++] = -(u * u);
    rowidx[k] = b, val[k++] = cj - (-u * u - 2.0 * c);
    if (i + 1 < n) rowidx[k] = b + 2, val[k++] = -c;
  }
  colptr[2 * n] = k;
  return 0;
}

/*
 * Integrates from t = 0, y = y_inout (y'(0) = f(y(0)), consistent) to t_end with scalar
 * tolerances, IDA's defaults otherwise (maximum order 5, Newton iteration), and writes
 * y(t_end) back into y_inout. stats: steps, residual evaluations, Jacobian evaluations,
 * linear-solver setups (KLU factorisations), error-test failures, nonlinear convergence
 * failures. Returns 0, or the failing SUNDIALS return code.
 */
int bruss_ida_solve(long n, double alpha, double rtol, double atol, double t_end,
                    double *y_inout, long *stats) {
  SUNContext ctx = NULL;
  void *mem = NULL;
  N_Vector yy = NULL, yp = NULL;
  SUNMatrix jac = NULL;
  SUNLinearSolver ls = NULL;
  Bruss p = {n, alpha * (double)(n + 1) * (double)(n + 1)};
  const long m = 2 * n;
  int flag = SUNContext_Create(NULL, &ctx);
  if (flag) return flag;
  yy = N_VNew_Serial(m, ctx);
  yp = N_VNew_Serial(m, ctx);
  jac = SUNSparseMatrix(m, m, 8 * n - 4, CSC_MAT, ctx);
  if (!yy || !yp || !jac) {
    flag = -100;
    goto done;
  }
  for (long k = 0; k < m; k++) NV_Ith_S(yy, k) = y_inout[k];
  bruss_rhs(&p, N_VGetArrayPointer(yy), N_VGetArrayPointer(yp));
  ls = SUNLinSol_KLU(yy, jac, ctx);
  mem = IDACreate(ctx);
  if (!ls || !mem) {
    flag = -101;
    goto done;
  }
  if ((flag = IDAInit(mem, residual, 0.0, yy, yp))) goto done;
  if ((flag = IDASStolerances(mem, rtol, atol))) goto done;
  if ((flag = IDASetUserData(mem, &p))) goto done;
  if ((flag = IDASetMaxOrd(mem, 5))) goto done;
  if ((flag = IDASetMaxNumSteps(mem, 500000))) goto done;
  if ((flag = IDASetStopTime(mem, t_end))) goto done;
  if ((flag = IDASetLinearSolver(mem, ls, jac))) goto done;
  if ((flag = IDASetJacFn(mem, jacobian))) goto done;
  realtype tret = 0.0;
  flag = IDASolve(mem, t_end, &tret, yy, yp, IDA_NORMAL);
  if (flag < 0) goto done;
  flag = 0;
  for (long k = 0; k < m; k++) y_inout[k] = NV_Ith_S(yy, k);
  IDAGetNumSteps(mem, &stats[0]);
  IDAGetNumResEvals(mem, &stats[1]);
  IDAGetNumJacEvals(mem, &stats[2]);
  IDAGetNumLinSolvSetups(mem, &stats[3]);
  IDAGetNumErrTestFails(mem, &stats[4]);
  IDAGetNumNonlinSolvConvFails(mem, &stats[5]);
done:
  if (mem) IDAFree(&mem);
  if (ls) SUNLinSolFree(ls);
  if (jac) SUNMatDestroy(jac);
  if (yp) N_VDestroy(yp);
  if (yy) N_VDestroy(yy);
  SUNContext_Free(&ctx);
  return flag;
}
