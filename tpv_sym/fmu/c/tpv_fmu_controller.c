/* tpv_fmu_controller.c: the sampled controller as an FMI 2.0 co-simulation model.
 *
 * The law is tpv_sampled_step of tpv_sampled.c (tpv_sym/model/sampled.py, the bytes of
 * generated/tpv_sampled.c), evaluated at the inputs (the plant state x and the reference
 * ref), the controller state xc (inside the FMU) and the parameters par, Ts:
 *   outputs  T, Gx, Gy, Gz, health: the command of the sample taken at the current inputs
 *            (direct feedthrough: recomputed whenever an input has been set), to be held by
 *            the importer over the next communication step (zero-order hold);
 *   fmi2DoStep(t, h): advances xc by one forward-Euler step xc <- xc + Ts xc_dot at the
 *            inputs last set, so one step per sample, h = Ts.
 * The parameter recovery selects the step:
 *   0 (the paper's law): tpv_sampled_step.  A sample whose health is not 0 (the law left the
 *     domain of Theorem 1, or a non-finite value) outputs the hold command, keeps xc, and ends
 *     the step with fmi2Discard; mode is 0 (law) or 2 (hold).
 *   1: tpv_supervised_step of tpv_supervisor.c (tpv_sym/model/supervisor.py, the same Function as
 *     tpv_sym.Controller(recovery=True)): the supervisor flies every sample (modes law,
 *     saturated, hold), so the step ends fmi2OK; health and mode report what happened (health 6:
 *     a quaternion input that is not unit).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "tpv_fmu.h"
#include "tpv_sampled.h"
#include "tpv_supervisor.h"

#define P(name) (s->r[TPV_VR_##name])

const char *tpv_model_check(const tpv_snapshot *s, char *msg, size_t n) {
    /* the conditions of tpv_sym.Params.validate that link several parameters; each alone
     * is range-checked by fmi2SetReal */
    int bad;
    if (tpv_fmu_par_check(s, msg, n)) return msg;
    if (tpv_par_check(s->r + TPV_VR_PAR, &bad)) {    /* the step's own check (tpv_sampled.h): the same domain */
        snprintf(msg, n, "%s = %.17g is outside the domain of tpv_par_check (tpv_sampled.h; par entry %d)",
                 bad >= 0 ? tpv_reals[TPV_VR_PAR + bad].name : "par", bad >= 0 ? s->r[TPV_VR_PAR + bad] : 0.0, bad);
        return msg;
    }
    if (tpv_fmu_estimate_check(s, P(MU1_HAT0), P(VARTHETA1_HAT0), P(VARTHETA2_HAT0), s->r + TPV_VR_B_HAT0X, msg, n)) return msg;
    if (fabs(P(THETA_BAR_HAT0)) > P(PROJ_B)) {
        snprintf(msg, n, "|theta_bar_hat0| = %.17g must be <= proj_B = %.17g (Lemma 1 starts inside the bound)",
                 fabs(P(THETA_BAR_HAT0)), P(PROJ_B));
        return msg;
    }
    if (!(P(TS) * P(C1) <= TPV_FMU_TS_C1_MAX * (1 + 1e-12))) {
        snprintf(msg, n, "Ts = %.17g s is too slow for c1 = %.17g: the sampling rule Ts c1 <= pi/20 "
                 "(Params.for_vehicle's omega_att <= 2 pi / (20 Ts), omega_att = 2 c1) needs Ts <= %.17g s",
                 P(TS), P(C1), TPV_FMU_TS_C1_MAX / P(C1));
        return msg;
    }
    if (P(RECOVERY) != 0.0 && P(RECOVERY) != 1.0) {
        snprintf(msg, n, "recovery = %.17g must be 0 (the paper's sampled law) or 1 (the recovery supervisor)",
                 P(RECOVERY));
        return msg;
    }
    return NULL;
}

void tpv_model_start(tpv_snapshot *s) {
    memcpy(s->r + TPV_VR_XC, s->r + TPV_VR_XC0, sizeof(double) * TPV_NXC);
}

/* One sample at the inputs: the outputs T, G, telemetry, health and mode; xc advanced in place. */
static int sample(tpv_snapshot *s, double *xc) {
    int health, mode;
    if (P(RECOVERY) != 0.0) {
        health = tpv_supervised_step(s->r + TPV_VR_X, xc, s->r + TPV_VR_REF, s->r + TPV_VR_PAR, s->r + TPV_VR_XC0,
                                     s->r[TPV_VR_TS], s->r + TPV_VR_T, s->r + TPV_VR_T + 1, s->r + TPV_VR_TEL,
                                     &mode);
    } else {
        health = tpv_sampled_step(s->r + TPV_VR_X, xc, s->r + TPV_VR_REF, s->r + TPV_VR_PAR, s->r[TPV_VR_TS],
                                  s->r + TPV_VR_T, s->r + TPV_VR_T + 1, s->r + TPV_VR_TEL);
        mode = health ? TPV_MODE_HOLD : TPV_MODE_LAW;
    }
    s->i[0] = health;
    s->i[1] = mode;
    return health;
}

fmi2Status tpv_model_calculate(tpv_snapshot *s, char *msg, size_t n) {
    double xc[TPV_NXC];
    (void)msg; (void)n;
    memcpy(xc, s->r + TPV_VR_XC, sizeof xc);          /* the outputs do not advance xc */
    sample(s, xc);
    return fmi2OK;
}

fmi2Status tpv_model_do_step(tpv_snapshot *s, double h, char *msg, size_t n) {
    const double Ts = s->r[TPV_VR_TS];
    int health;
    if (!(fabs(h - Ts) <= 1e-9 * Ts)) {
        snprintf(msg, n, "communicationStepSize = %.17g s differs from the sample period Ts = %.17g s (one step "
                 "per sample: set the parameter Ts, or step at Ts)", h, Ts);
        return fmi2Error;
    }
    health = sample(s, s->r + TPV_VR_XC);
    if (health && P(RECOVERY) == 0.0) {
        snprintf(msg, n, "health %d (%s) at t = %.17g s: %s; the outputs hold the hold command "
                 "(T = g/theta0, Gamma = -c2 omega) and xc is kept", health,
                 health < TPV_N_HEALTH ? tpv_health_names[health] : "?", s->time,
                 health < TPV_N_HEALTH ? tpv_health_why[health] : "unknown code");
        return fmi2Discard;
    }
    return fmi2OK;
}
