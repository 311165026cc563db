/* Sampled-data simulation of the tpv_sym closed loop (tpv_sym/sim/sampled.py).
 *
 * The controller is tpv_sampled_step of generated/tpv_sampled.c (the one implementation
 * of "the controller at f Hz with a zero-order hold", tpv_sym/model/sampled.py; compiled here
 * from the same generated source): at each sample t_k = k Ts it evaluates the law at
 * (x(t_k), xc_k, ref(t_k)), returns the command and advances xc by forward Euler.  The
 * command is held over [t_k, t_k + Ts) while the plant (1a)-(1b) with its disturbances
 * (tpv_sd_plant, generated for the run's disturbance) is integrated by classical RK4 with
 * `substeps` steps per sample; the quaternion is renormalised after each sample, as in
 * examples/embed_c/sil.c.  Every out_every samples the state is recorded; at the end the
 * recorded signals (tpv_nat_sig, as the native continuous path) are evaluated at those
 * times.  All in one call.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "tpv_failures.h"   /* TPV_FAIL_*: the failure table, tpv_sym/failures.py */
#include "tpv_sampled.h"
#include "tpv_sd_fun.h"

#define NX 13
#ifndef TPV_NZ
#error "compile with -DTPV_NZ=<state size>"
#endif
#define NXC (TPV_NZ - NX)
#ifndef TPV_NREF
#error "compile with -DTPV_NREF=<reference size>"
#endif
#ifndef TPV_NPAR
#error "compile with -DTPV_NPAR=<controller parameter count>"
#endif

typedef struct {
    const double *pp;              /* [plant_par, dist_scale] */
    casadi_int *iw;
    double *w;
} sd_user;

static void plant(const sd_user *u, const double *x, double T, const double *G, const double *d, double *xd) {
    const double *arg[5] = {x, &T, G, d, u->pp};
    double *res[1] = {xd};
    tpv_sd_plant(arg, res, u->iw, u->w, 0);
}

static void disturbance(const sd_user *u, double t, double *d) {
    const double *arg[2] = {&t, u->pp};
    double *res[1] = {d};
    tpv_sd_dist(arg, res, u->iw, u->w, 0);
}

/* One classical RK4 step of the plant with the command (T, G) held; d0 = dist(t) on
 * entry, dist(t + h) on return (shared with the next step). */
static void rk4(const sd_user *u, double t, double h, double *x, double T, const double *G, double *d0) {
    double k1[NX], k2[NX], k3[NX], k4[NX], y[NX], dm[6];
    disturbance(u, t + 0.5 * h, dm);
    plant(u, x, T, G, d0, k1);
    for (int i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * h * k1[i];
    plant(u, y, T, G, dm, k2);
    for (int i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * h * k2[i];
    plant(u, y, T, G, dm, k3);
    for (int i = 0; i < NX; ++i) y[i] = x[i] + h * k3[i];
    disturbance(u, t + h, d0);
    plant(u, y, T, G, d0, k4);
    for (int i = 0; i < NX; ++i) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/* p = [par (TPV_NPAR), plant_par, dist_scale]; z0 = [x0, xc0].
 * Z, S: (n_samples / out_every + 1) rows of the state and of tpv_nat_sig.
 * stop: NULL, or a flag another thread sets on SIGINT/SIGTERM (interrupt.c_call()),
 * read before every sample; when nonzero the run stops there (keeping the rows recorded
 * so far and their signals) and returns TPV_FAIL_INTERRUPTED.
 * Returns 0 (horizon reached), the health code of the first unhealthy sample
 * (TPV_HEALTH_*, tpv_sampled.h, = TPV_FAIL_*), TPV_FAIL_NON_FINITE if the plant state became
 * non-finite, TPV_FAIL_SETUP_FAILED or TPV_FAIL_INTERRUPTED;
 * *n_good = rows of Z and S written (kept up to date during the call, for a progress
 * thread), *k_fail = the sample index where it stopped. */
int tpv_sampled_simulate(const double *p, const double *z0, long n_samples, double Ts, int out_every,
                         int substeps, double *Z, double *S, int *n_good, long *k_fail,
                         const volatile int *stop) {
    casadi_int sz_arg, sz_res, sz_iw, sz_w, a, r, iw, w;
    tpv_sd_plant_work(&sz_arg, &sz_res, &sz_iw, &sz_w);
    tpv_sd_ref_work(&a, &r, &iw, &w); if (iw > sz_iw) sz_iw = iw; if (w > sz_w) sz_w = w;
    tpv_sd_dist_work(&a, &r, &iw, &w); if (iw > sz_iw) sz_iw = iw; if (w > sz_w) sz_w = w;
    tpv_nat_sig_work(&a, &r, &iw, &w); if (iw > sz_iw) sz_iw = iw; if (w > sz_w) sz_w = w;
    const int ns = (int)tpv_nat_sig_sparsity_out(0)[0];
    sd_user u = {p + TPV_NPAR, malloc(sizeof(casadi_int) * (size_t)(sz_iw + 1)),
                 malloc(sizeof(double) * (size_t)(sz_w + 1))};
    double x[NX], xc[NXC], ref[TPV_NREF], T, G[3], d[6];
    int code = 0, good = 1;
    long k = 0;
    const double h = Ts / substeps;
    memcpy(x, z0, sizeof x);
    memcpy(xc, z0 + NX, sizeof xc);
    memcpy(Z, z0, sizeof(double) * TPV_NZ);
    if (!u.iw || !u.w) { code = TPV_FAIL_SETUP_FAILED; goto done; }
    disturbance(&u, 0.0, d);
    for (k = 0; k < n_samples; ++k) {
        const double t = k * Ts;
        if (stop && *stop) { code = TPV_FAIL_INTERRUPTED; break; }
        {
            const double *arg[1] = {&t};
            double *res[1] = {ref};
            tpv_sd_ref(arg, res, u.iw, u.w, 0);
        }
        const int health = tpv_sampled_step(x, xc, ref, p, Ts, &T, G, NULL);
        if (health) { code = health == TPV_HEALTH_BAD_PAR ? TPV_FAIL_BAD_PAR : health; break; }   /* 0-5: the codes */
        for (int i = 0; i < substeps; ++i) rk4(&u, t + i * h, h, x, T, G, d);
        const double nq = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
        for (int i = 6; i < 10; ++i) x[i] /= nq;
        int finite = 1;
        for (int i = 0; i < NX; ++i) finite = finite && isfinite(x[i]);
        if (!finite) { code = TPV_FAIL_NON_FINITE; ++k; break; }
        if ((k + 1) % out_every == 0) {
            memcpy(Z + (size_t)good * TPV_NZ, x, sizeof x);
            memcpy(Z + (size_t)good * TPV_NZ + NX, xc, sizeof xc);
            ++good;
            *(volatile int *)n_good = good;       /* read by a progress thread while the call runs */
        }
    }
    for (int i = 0; i < good; ++i) {
        const double t = (double)i * out_every * Ts;
        const double *arg[3] = {&t, Z + (size_t)i * TPV_NZ, p};
        double *res[1] = {S + (size_t)i * ns};
        tpv_nat_sig(arg, res, u.iw, u.w, 0);
    }
done:
    *n_good = good;
    *k_fail = k;
    free(u.iw);
    free(u.w);
    return code;
}
