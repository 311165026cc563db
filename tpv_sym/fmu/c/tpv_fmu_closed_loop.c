/* tpv_fmu_closed_loop.c: plant (1) and controller (9)-(47), (63)-(66) as an FMI 2.0
 * model-exchange model.
 *
 * States z = [x (13), xc (12)] under trajectory.csv's names; their derivatives and the
 * outputs (the reference and the signals F, T, Gamma, Q_d, omega_d) are tpv_cl_ode and
 * tpv_cl_out of tpv_cl_fun.c, CasADi's C of the closed loop tpv_sym integrates, with the
 * Section 5 helix and disturbances as functions of time and the parameter packing
 * p = [par, plant_par = (m, Jx, Jy, Jz, g), dist_scale].  No event indicators: the
 * model is continuous (nu_eps > 0 smooths the sign term (45); nu_eps = 0 is the paper's
 * discontinuous law, on which an integrator chatters).  An integrator step after which
 * kappa1, kappa2 or theta_hat = theta0 + theta_bar_hat has reached 0, or a state is not
 * finite, asks the importer to terminate (fmi2CompletedIntegratorStep), as simulate()
 * stops there.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tpv_fmu.h"
#include "tpv_cl_fun.h"

#define P(name) (s->r[TPV_VR_##name])
#define NP (TPV_NPAR + 6)

static void pack(const tpv_snapshot *s, double *p) {
    memcpy(p, s->r + TPV_VR_PAR, sizeof(double) * TPV_NPAR);
    p[TPV_NPAR + 0] = P(M);
    p[TPV_NPAR + 1] = P(JX);
    p[TPV_NPAR + 2] = P(JY);
    p[TPV_NPAR + 3] = P(JZ);
    p[TPV_NPAR + 4] = P(G);         /* Params has one g, for the plant and the controller */
    p[TPV_NPAR + 5] = P(DIST_SCALE);
}

const char *tpv_model_check(const tpv_snapshot *s, char *msg, size_t n) {
    if (tpv_fmu_par_check(s, msg, n)) return msg;
    const double nq = sqrt(P(QX) * P(QX) + P(QY) * P(QY) + P(QZ) * P(QZ) + P(QW) * P(QW));
    if (!(P(THETA0) - P(PROJ_B) <= 1.0 / P(M) && 1.0 / P(M) <= P(THETA0) + P(PROJ_B))) {
        snprintf(msg, n, "the projection interval theta0 +- proj_B = [%.17g, %.17g] 1/kg must contain the plant's "
                 "1/m = %.17g 1/kg (Lemma 1 p2, Remark 1)", P(THETA0) - P(PROJ_B), P(THETA0) + P(PROJ_B), 1.0 / P(M));
        return msg;
    }
    if (fabs(P(THETABAR_HAT)) > P(PROJ_B)) {
        snprintf(msg, n, "|thetabar_hat(0)| = %.17g must be <= proj_B = %.17g (Lemma 1 starts inside the bound)",
                 fabs(P(THETABAR_HAT)), P(PROJ_B));
        return msg;
    }
    if (!(P(KAPPA1) > 0) || !(P(KAPPA2) > 0)) {
        snprintf(msg, n, "kappa1(0) = %.17g and kappa2(0) = %.17g must be > 0 (Phi1 (16), Phi2 (30))", P(KAPPA1),
                 P(KAPPA2));
        return msg;
    }
    if (!(P(MU1_HAT) >= 0) || !(P(VARTHETA1_HAT) >= 0) || !(P(VARTHETA2_HAT) >= 0)) {
        snprintf(msg, n, "mu1_hat(0), vartheta1_hat(0), vartheta2_hat(0) = %.17g, %.17g, %.17g must be >= 0 "
                 "(estimates of positive bounds)", P(MU1_HAT), P(VARTHETA1_HAT), P(VARTHETA2_HAT));
        return msg;
    }
    if (tpv_fmu_estimate_check(s, P(MU1_HAT), P(VARTHETA1_HAT), P(VARTHETA2_HAT), s->r + TPV_VR_BX_HAT, msg, n)) return msg;
    if (!(fabs(nq - 1.0) <= TPV_QUAT_TOL)) {
        snprintf(msg, n, "the quaternion (qx, qy, qz, qw) must be unit, ||q|| = %.17g", nq);
        return msg;
    }
    return NULL;
}

void tpv_model_start(tpv_snapshot *s) { (void)s; }

#define MAX2(a, b) ((a) > (b) ? (a) : (b))

fmi2Status tpv_model_calculate(tpv_snapshot *s, char *msg, size_t n) {
    double p[NP];
    const double *arg[3];
    double *res[1];
    long long int iw[MAX2(tpv_cl_ode_SZ_IW, tpv_cl_out_SZ_IW) + 1];
    double w[MAX2(tpv_cl_ode_SZ_W, tpv_cl_out_SZ_W) + 1];
    (void)msg; (void)n;
    pack(s, p);
    arg[0] = &s->time; arg[1] = s->r + TPV_VR_STATES; arg[2] = p;
    res[0] = s->r + TPV_VR_DERIVATIVES;
    tpv_cl_ode(arg, res, iw, w, 0);
    res[0] = s->r + TPV_VR_OUT;
    tpv_cl_out(arg, res, iw, w, 0);
    return fmi2OK;
}

int tpv_model_left_domain(const tpv_snapshot *s, char *msg, size_t n) {
    int k;
    for (k = 0; k < TPV_N_STATES; ++k)
        if (!isfinite(s->r[TPV_VR_STATES + k])) {
            snprintf(msg, n, "the state %s is not finite", tpv_reals[TPV_VR_STATES + k].name);
            return 1;
        }
    if (P(KAPPA1) <= 0) { snprintf(msg, n, "kappa1 reached 0 (Phi1 (16) becomes singular)"); return 1; }
    if (P(KAPPA2) <= 0) { snprintf(msg, n, "kappa2 reached 0 (Phi2 (30) becomes singular)"); return 1; }
    if (P(THETA0) + P(THETABAR_HAT) <= 0) {
        snprintf(msg, n, "theta_hat reached 0 (T = ||F - g zhat||/theta_hat (63) is singular)");
        return 1;
    }
    return 0;
}
