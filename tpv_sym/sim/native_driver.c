/* Native CVODES driver of the tpv_sym closed loop (tpv_sym/sim/native.py).
 *
 * One call integrates the whole horizon: SUNDIALS CVODES (BDF, Newton, dense LU)
 * on the generated closed-loop right-hand side tpv_nat_rhs and its state Jacobian
 * tpv_nat_jac (CasADi code generation of the same expressions simulate.py
 * integrates), restarting CVODES every n_chunk output steps exactly as the CasADi
 * path does (simulate.py, chunk = 0.25 s), then evaluates the recorded signals
 * tpv_nat_sig at every output time and diagnoses the failure, all without
 * returning to Python.  Compiled and loaded by native.py; the generated functions
 * come in through tpv_nat_fun.h.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_types.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "tpv_nat_fun.h"

#if !defined(SUNDIALS_DOUBLE_PRECISION)
#error "tpv_sym needs SUNDIALS built with double precision"
#endif

/* Return codes besides the (negative) CVODES flags: TPV_FAIL_* of the failure table
 * (tpv_sym/failures.py, written beside this file as tpv_failures.h when it is compiled).
 * TPV_FAIL_INTERRUPTED: *stop became nonzero (SIGINT/SIGTERM, tpv_sym/interrupt.py). */
#include "tpv_failures.h"

typedef struct {
    const double *p;              /* [par, plant_par, dist_scale] */
    casadi_int *iw;
    double *w;
} tpv_user;

static int rhs(double t, N_Vector y, N_Vector ydot, void *ud) {
    tpv_user *u = (tpv_user *)ud;
    const double *arg[3] = {&t, N_VGetArrayPointer(y), u->p};
    double *res[1] = {N_VGetArrayPointer(ydot)};
    return tpv_nat_rhs(arg, res, u->iw, u->w, 0) ? -1 : 0;
}

static int jac(double t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1, N_Vector t2, N_Vector t3) {
    tpv_user *u = (tpv_user *)ud;
    const double *arg[3] = {&t, N_VGetArrayPointer(y), u->p};
    double *res[1] = {SM_DATA_D(J)};       /* dense, column-major: the layout of the generated output */
    (void)fy; (void)t1; (void)t2; (void)t3;
    return tpv_nat_jac(arg, res, u->iw, u->w, 0) ? -1 : 0;
}

/* The Newton matrix M = I - gamma J (TPV_NZ x TPV_NZ, TPV_NZ = NX + NXC of layout.py) is factored
 * by a dense LU with partial pivoting written for that size, known at compile time,
 * the algorithm of SUNDIALS' SUNLinSol_Dense (row swaps across the whole matrix,
 * unit-lower L and U in place of A, column-major), skipping the zero multipliers of the
 * sparse closed-loop Jacobian.  Profiled on Section 5, SUNDIALS' generic dense kernels
 * took 40 % of the run; this one, unrolled by the compiler for the fixed size, a
 * fraction of that.  CVODES still owns M: it forms it in A, this solver factors A in
 * place and solves with it, as SUNLinSol_Dense does. */
#ifndef TPV_NZ
#error "compile with -DTPV_NZ=<state size>"
#endif
#define NZ TPV_NZ

typedef struct { int piv[NZ]; } tpv_lu;

static SUNLinearSolver_Type lu_type(SUNLinearSolver S) { (void)S; return SUNLINEARSOLVER_DIRECT; }
static SUNLinearSolver_ID lu_id(SUNLinearSolver S) { (void)S; return SUNLINEARSOLVER_CUSTOM; }
static int lu_init(SUNLinearSolver S) { (void)S; return 0; }

static int lu_setup(SUNLinearSolver S, SUNMatrix A) {
    double *a = SM_DATA_D(A);
    int *piv = ((tpv_lu *)S->content)->piv;
    for (int k = 0; k < NZ; ++k) {
        int p = k;
        double amax = fabs(a[k + k * NZ]);
        for (int i = k + 1; i < NZ; ++i)
            if (fabs(a[i + k * NZ]) > amax) { amax = fabs(a[i + k * NZ]); p = i; }
        piv[k] = p;
        if (a[p + k * NZ] == 0.0) return k + 1;         /* singular: recoverable, CVODES retries */
        if (p != k)
            for (int j = 0; j < NZ; ++j) { double t = a[k + j * NZ]; a[k + j * NZ] = a[p + j * NZ]; a[p + j * NZ] = t; }
        const double r = 1.0 / a[k + k * NZ];
        for (int i = k + 1; i < NZ; ++i) a[i + k * NZ] *= r;
        for (int j = k + 1; j < NZ; ++j) {
            const double akj = a[k + j * NZ];
            if (akj != 0.0)
                for (int i = k + 1; i < NZ; ++i) a[i + j * NZ] -= akj * a[i + k * NZ];
        }
    }
    return 0;
}

static int lu_solve(SUNLinearSolver S, SUNMatrix A, N_Vector xv, N_Vector bv, double tol) {
    const double *a = SM_DATA_D(A);
    const int *piv = ((tpv_lu *)S->content)->piv;
    double *x = N_VGetArrayPointer(xv);
    const double *b = N_VGetArrayPointer(bv);
    (void)tol;
    if (x != b) memcpy(x, b, sizeof(double) * NZ);
    for (int k = 0; k < NZ; ++k)           /* P b: every row swap first, as L is stored swapped */
        if (piv[k] != k) { double t = x[k]; x[k] = x[piv[k]]; x[piv[k]] = t; }
    for (int k = 0; k < NZ; ++k) {
        const double xk = x[k];
        if (xk != 0.0)
            for (int i = k + 1; i < NZ; ++i) x[i] -= a[i + k * NZ] * xk;
    }
    for (int k = NZ - 1; k >= 0; --k) {
        x[k] /= a[k + k * NZ];
        const double xk = x[k];
        for (int i = 0; i < k; ++i) x[i] -= a[i + k * NZ] * xk;
    }
    return 0;
}

static int lu_free(SUNLinearSolver S) {
    if (!S) return 0;
    free(S->content);
    S->content = NULL;
    SUNLinSolFreeEmpty(S);
    return 0;
}

static SUNLinearSolver lu_new(SUNContext ctx) {
    SUNLinearSolver S = SUNLinSolNewEmpty(ctx);
    if (!S) return NULL;
    S->ops->gettype = lu_type;
    S->ops->getid = lu_id;
    S->ops->initialize = lu_init;
    S->ops->setup = lu_setup;
    S->ops->solve = lu_solve;
    S->ops->free = lu_free;
    S->content = calloc(1, sizeof(tpv_lu));
    if (!S->content) { SUNLinSolFreeEmpty(S); return NULL; }
    return S;
}

/* The same fixed size for the two dense-matrix operations CVODES applies to form M at
 * every setup (copy of the saved Jacobian, then M = I + c M): SUNDIALS' generic dense
 * versions took 14 % of the run.  Installed in the ops table of the matrix given to
 * CVODES and of its clones (SUNDIALS' documented way to customise a SUNMatrix). */
static SUNMatrix mat_clone(SUNMatrix A);

static int mat_copy(SUNMatrix A, SUNMatrix B) {
    memcpy(SM_DATA_D(B), SM_DATA_D(A), sizeof(double) * NZ * NZ);
    return 0;
}

static int mat_scaleaddi(double c, SUNMatrix A) {
    double *a = SM_DATA_D(A);
    for (int i = 0; i < NZ * NZ; ++i) a[i] *= c;
    for (int j = 0; j < NZ; ++j) a[j + j * NZ] += 1.0;
    return 0;
}

static SUNMatrix mat_fixed(SUNMatrix A) {
    if (A) { A->ops->copy = mat_copy; A->ops->scaleaddi = mat_scaleaddi; A->ops->clone = mat_clone; }
    return A;
}

static SUNMatrix mat_clone(SUNMatrix A) { return mat_fixed(SUNDenseMatrix(NZ, NZ, A->sunctx)); }

/* Domain of Theorem 1 at one output state z (TPV_FAIL_OK if inside). */
static int diagnose(const double *z, int nz, int i_kappa1, int i_kappa2, int i_theta_bar, double theta0) {
    for (int i = 0; i < nz; ++i)
        if (!isfinite(z[i])) return TPV_FAIL_NON_FINITE;
    if (z[i_kappa1] <= 0) return TPV_FAIL_KAPPA1_ZERO;
    if (z[i_kappa2] <= 0) return TPV_FAIL_KAPPA2_ZERO;
    if (theta0 + z[i_theta_bar] <= 0) return TPV_FAIL_THETA_HAT_ZERO;
    return TPV_FAIL_OK;
}

#if SUNDIALS_VERSION_MAJOR < 7
/* CVODES' messages are not printed: the return code says what failed, and simulate.py
 * words the reason (as it does for the CasADi path, whose warnings are disabled too). */
static void silent(int code, const char *module, const char *function, char *msg, void *ud) {
    (void)code; (void)module; (void)function; (void)msg; (void)ud;
}
#endif

/* How soon F = f(u) reaches its box |F_i| = Um if F' = w (9)-(10) holds on, from the
 * signals s of one state (INFINITY if w pushes no component outward). */
static double time_to_saturation(const double *s, int i_F, int i_w, double Um) {
    double t_sat = INFINITY;
    for (int i = 0; i < 3; ++i) {
        const double F = s[i_F + i], wv = s[i_w + i];
        if (F * wv > 0 && (Um - fabs(F)) / fabs(wv) < t_sat) t_sat = (Um - fabs(F)) / fabs(wv);
    }
    return t_sat;
}

static void add_stats(void *mem, long *stats) {
    long v;
    CVodeGetNumSteps(mem, &v); stats[0] += v;
    CVodeGetNumRhsEvals(mem, &v); stats[1] += v;
    CVodeGetNumJacEvals(mem, &v); stats[2] += v;
    CVodeGetNumErrTestFails(mem, &v); stats[3] += v;
    CVodeGetNumNonlinSolvConvFails(mem, &v); stats[4] += v;
    CVodeGetNumLinSolvSetups(mem, &v); stats[5] += v;
}

/* Integrate z' = f(t, z, p) from z0 at t = 0 over n_total output steps of dt.
 *
 * Z       (n_total + 1) x nz, row-major: the states at the output times (row 0 = z0).
 * S       (n_total + 1) x ns: tpv_nat_sig at those times (reference, then the signals).
 * stats   steps, rhs evaluations, Jacobians, error-test failures, Newton failures,
 *         linear-solver setups (summed over the restarts).
 * n_good  the number of good rows of Z and S (1 + the good output steps); kept up to date
 *         during the call (for a progress thread), final when it returns.
 * step_budget  CVODES steps allowed for one output step before checking whether F is
 *         saturating (then the run stops there); up to max_num_steps otherwise.
 * t_sat   for a CVODES failure: how soon F = f(u) would reach its box |F_i| = Um if
 *         F' = w held on, at the last good state (INFINITY if never): (9)-(10).
 * stop    NULL, or a flag another thread sets on SIGINT/SIGTERM (interrupt.c_call()):
 *         read before every output step; when nonzero the run stops there, keeping the
 *         rows integrated so far (and their signals), and returns TPV_FAIL_INTERRUPTED.
 * Returns TPV_FAIL_OK, a TPV_FAIL_* domain exit (the first bad row is not counted in n_good),
 * TPV_FAIL_INTERRUPTED, or the negative CVODES flag of the failed call.
 */
int tpv_native_simulate(const double *p, const double *z0, int n_total, double dt, int n_chunk,
                        double rtol, double atol, long max_num_steps, long step_budget,
                        int i_kappa1, int i_kappa2, int i_theta_bar, double theta0,
                        int i_F, int i_w, double Um,
                        double *Z, double *S, long *stats, int *n_good, double *t_sat,
                        const volatile int *stop) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w, a, r, iw, w;
    tpv_nat_rhs_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    tpv_nat_jac_work(&a, &r, &iw, &w); if (iw > sz_iw) sz_iw = iw; if (w > sz_w) sz_w = w;
    tpv_nat_sig_work(&a, &r, &iw, &w); if (iw > sz_iw) sz_iw = iw; if (w > sz_w) sz_w = w;
    const int nz = NZ;
    const int ns = (int)tpv_nat_sig_sparsity_out(0)[0];
    tpv_user ud = {p, malloc(sizeof(casadi_int) * (size_t)(sz_iw + 1)), malloc(sizeof(double) * (size_t)(sz_w + 1))};
    double *scratch = malloc(sizeof(double) * (size_t)ns);
    int code = TPV_FAIL_OK, k = 0, good = 1;
    SUNContext ctx = NULL;
    void *mem = NULL;
    N_Vector y = NULL;
    SUNMatrix A = NULL;
    SUNLinearSolver LS = NULL;
    memset(stats, 0, 6 * sizeof(long));
    *t_sat = INFINITY;
    memcpy(Z, z0, sizeof(double) * (size_t)nz);
#if SUNDIALS_VERSION_MAJOR >= 7
    if (SUNContext_Create(SUN_COMM_NULL, &ctx)) { code = TPV_FAIL_SETUP_FAILED; goto done; }
    SUNContext_ClearErrHandlers(ctx);
#else
    if (SUNContext_Create(NULL, &ctx)) { code = TPV_FAIL_SETUP_FAILED; goto done; }
#endif
    y = N_VNew_Serial(nz, ctx);
    A = mat_fixed(SUNDenseMatrix(nz, nz, ctx));
    LS = lu_new(ctx);
    mem = CVodeCreate(CV_BDF, ctx);
    if (!ud.iw || !ud.w || !scratch || !y || !A || !LS || !mem) { code = TPV_FAIL_SETUP_FAILED; goto done; }
    memcpy(N_VGetArrayPointer(y), z0, sizeof(double) * (size_t)nz);
    if (CVodeInit(mem, rhs, 0.0, y) || CVodeSStolerances(mem, rtol, atol) || CVodeSetUserData(mem, &ud)
        || CVodeSetLinearSolver(mem, LS, A) || CVodeSetJacFn(mem, jac) || CVodeSetMaxNumSteps(mem, step_budget < max_num_steps ? step_budget : max_num_steps)
#if SUNDIALS_VERSION_MAJOR < 7
        || CVodeSetErrHandlerFn(mem, silent, NULL)
#endif
        ) {
        code = TPV_FAIL_SETUP_FAILED; goto done;
    }
    while (k < n_total && code == TPV_FAIL_OK) {
        const int n = n_chunk < n_total - k ? n_chunk : n_total - k;
        if (k > 0) CVodeReInit(mem, k * dt, y);            /* the chunk restart of simulate.py */
        CVodeSetStopTime(mem, (k + n) * dt);
        for (int j = 1; j <= n; ++j) {
            double tret;
            if (stop && *stop) { code = TPV_FAIL_INTERRUPTED; break; }
            int flag = CVode(mem, (k + j) * dt, y, &tret, CV_NORMAL);
            if (flag == CV_TOO_MUCH_WORK && step_budget < max_num_steps) {
                /* step_budget steps for one output step: unless F = f(u) is at its box with
                 * F' = w pushing outward (u of (10) escaping, the failure simulate.py then
                 * reports), spend the rest of max_num_steps on it, as the CasADi path does. */
                const double *arg[3] = {&tret, N_VGetArrayPointer(y), p};
                double *res[1] = {scratch};
                tpv_nat_sig(arg, res, ud.iw, ud.w, 0);
                if (!(time_to_saturation(scratch, i_F, i_w, Um) <= 2 * dt)) {
                    CVodeSetMaxNumSteps(mem, max_num_steps - step_budget);
                    flag = CVode(mem, (k + j) * dt, y, &tret, CV_NORMAL);
                    CVodeSetMaxNumSteps(mem, step_budget);
                }
            }
            if (flag < 0) { code = flag; break; }
            const double *yv = N_VGetArrayPointer(y);
            const int bad = diagnose(yv, nz, i_kappa1, i_kappa2, i_theta_bar, theta0);
            if (bad) { code = bad; break; }
            memcpy(Z + (size_t)(k + j) * nz, yv, sizeof(double) * (size_t)nz);
            good = k + j + 1;
            *(volatile int *)n_good = good;       /* read by a progress thread while the call runs */
        }
        add_stats(mem, stats);
        k += n;
    }
    /* The recorded signals at every good output time, in the same pass. */
    for (int i = 0; i < good; ++i) {
        const double t = i * dt;
        const double *arg[3] = {&t, Z + (size_t)i * nz, p};
        double *res[1] = {S + (size_t)i * ns};
        tpv_nat_sig(arg, res, ud.iw, ud.w, 0);
    }
    if (code < 0) *t_sat = time_to_saturation(S + (size_t)(good - 1) * ns, i_F, i_w, Um);
done:
    *n_good = good;
    if (mem) CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
    free(ud.iw);
    free(ud.w);
    free(scratch);
    return code;
}
