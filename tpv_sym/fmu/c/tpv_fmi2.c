/* tpv_fmi2.c: the FMI 2.0 interface of the tpv_sym FMUs (after the shape of the Modelica
 * Association's Reference FMUs: one generic wrapper, one model file per FMU).
 *
 * Every Real variable is r[value reference] of the instance's snapshot (tpv_fmu.h); the
 * generated table tpv_reals[] (tpv_fmu_model.h, written with modelDescription.xml from the
 * same Python list) says which may be set when, and the accepted range of each.
 *
 * Status codes: a call in the wrong state, an unknown value reference, setting a calculated
 * variable, a non-finite or out-of-range value, or inconsistent parameters return fmi2Error
 * with one logger line naming the variable and the condition; the value is not stored and
 * the instance then accepts only fmi2Get*, fmi2Reset and fmi2FreeInstance.  A co-simulation
 * step at which the model leaves its domain returns fmi2Discard (the step's outputs are
 * defined; fmi2GetBooleanStatus(fmi2Terminated) is then true); a model-exchange derivative
 * that is not finite returns fmi2Discard, so the integrator can retry a smaller step.
 * The interface the FMU does not declare (model exchange in a co-simulation FMU and the
 * reverse) is present and returns fmi2Error.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tpv_fmu.h"

typedef enum {
    ST_INSTANTIATED = 1, ST_INIT = 2, ST_STEP = 4, ST_EVENT = 8, ST_CONT = 16, ST_TERMINATED = 32,
    ST_ERROR = 64
} tpv_state;

#define ST_ANY (ST_INSTANTIATED | ST_INIT | ST_STEP | ST_EVENT | ST_CONT | ST_TERMINATED | ST_ERROR)
#define ST_RUNNING (ST_STEP | ST_EVENT | ST_CONT)

typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    fmi2Type type;
    tpv_state state;
    tpv_snapshot s;
} tpv_instance;

#define SERIAL_MAGIC 0x74707631     /* "tpv1" */

static void log_line(tpv_instance *c, fmi2Status status, const char *category, const char *fmt, ...) {
    char buf[640], esc[1300];
    size_t i, j = 0;
    va_list ap;
    if (!c || !c->cb.logger) return;
    if (status == fmi2OK && !c->logging) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    for (i = 0; buf[i] && j + 2 < sizeof esc; ++i) {   /* the logger takes a format string */
        if (buf[i] == '%') esc[j++] = '%';
        esc[j++] = buf[i];
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name, status, category, esc);
}

static fmi2Status fail(tpv_instance *c, const char *fmt, const char *a, const char *b) {
    log_line(c, fmi2Error, "logStatusError", fmt, a, b);
    if (c) c->state = ST_ERROR;
    return fmi2Error;
}

static const char *state_name(tpv_state st) {
    switch (st) {
        case ST_INSTANTIATED: return "instantiated";
        case ST_INIT: return "initialization mode";
        case ST_STEP: return "step mode";
        case ST_EVENT: return "event mode";
        case ST_CONT: return "continuous-time mode";
        case ST_TERMINATED: return "terminated";
        default: return "error (call fmi2Reset or fmi2FreeInstance)";
    }
}

/* 0 when c may call `function` in its current state; else logs and returns 1. */
static int bad_state(tpv_instance *c, const char *function, int allowed) {
    if (!c) return 1;
    if (c->state & allowed) return 0;
    log_line(c, fmi2Error, "logStatusError", "%s must not be called in state %s", function, state_name(c->state));
    c->state = ST_ERROR;
    return 1;
}

static void reset_values(tpv_instance *c) {
    int k;
    memset(&c->s, 0, sizeof c->s);
    for (k = 0; k < TPV_N_REAL; ++k) c->s.r[k] = tpv_reals[k].start;
    c->s.dirty = 1;
}

static fmi2Status calculate(tpv_instance *c) {
    char msg[512] = "";
    fmi2Status st;
    if (!c->s.dirty || !(c->state & (ST_INIT | ST_RUNNING | ST_TERMINATED))) return fmi2OK;
    st = tpv_model_calculate(&c->s, msg, sizeof msg);
    c->s.dirty = 0;
    if (st != fmi2OK && msg[0]) log_line(c, st, st == fmi2Error ? "logStatusError" : "logStatusDiscard", "%s", msg);
    return st;
}

/* ---------------------------------------------------------------- the controller's parameters */

#define P(name) (s->r[TPV_VR_##name])

/* The conditions of tpv_sym.Params.validate on the controller parameters both FMUs have that
 * link several of them or that a range cannot state (each alone is range-checked by
 * fmi2SetReal); a model's tpv_model_check calls it first. */
const char *tpv_fmu_par_check(const tpv_snapshot *s, char *msg, size_t n) {
    int k;
    if (!(P(UM) < P(G))) {
        snprintf(msg, n, "Um = %.17g must be < g = %.17g (Theorem 1 needs F != g zhat, (65))", P(UM), P(G));
        return msg;
    }
    if (!(P(THETA0) > P(PROJ_B) + P(PROJ_EPS))) {
        snprintf(msg, n, "theta0 = %.17g must be > proj_B + proj_eps = %.17g (Remark 1: theta_hat = theta0 + "
                 "theta_bar_hat stays > 0)", P(THETA0), P(PROJ_B) + P(PROJ_EPS));
        return msg;
    }
    if (P(SHORTEST_ROTATION) != 0.0 && P(SHORTEST_ROTATION) != 1.0) {
        snprintf(msg, n, "shortest_rotation = %.17g must be 0 (the paper's law) or 1", P(SHORTEST_ROTATION));
        return msg;
    }
    if (P(YAW_TRACKING) != 0.0 && P(YAW_TRACKING) != 1.0) {
        snprintf(msg, n, "yaw_tracking = %.17g must be 0 (the paper's extraction) or 1", P(YAW_TRACKING));
        return msg;
    }
    if (P(THETA_CLIP) != 0.0 && P(THETA_CLIP) != 1.0) {      /* the step tests > 0: 0.5 would fly the variant */
        snprintf(msg, n, "theta_clip = %.17g must be 0 (the paper's law) or 1 (the sampled projection of (38))",
                 P(THETA_CLIP));
        return msg;
    }
    if (P(PROJ_N) != floor(P(PROJ_N))) {
        snprintf(msg, n, "proj_n = %.17g must be a non-negative integer (Lemma 1, p4)", P(PROJ_N));
        return msg;
    }
    for (k = 0; k < TPV_N_REAL; ++k) {       /* every other switch of par (fmi2SetReal checks [0, 1] only) */
        const tpv_real_var *var = &tpv_reals[k];
        if (var->whole && s->r[k] != floor(s->r[k])) {
            if (var->lo == 0.0 && var->hi == 1.0)
                snprintf(msg, n, "%s = %.17g must be 0 (the paper's law) or 1 (the variant)", var->name, s->r[k]);
            else
                snprintf(msg, n, "%s = %.17g must be a whole number", var->name, s->r[k]);
            return msg;
        }
    }
    return NULL;
}

/* Params.validate's start of the bounded estimates inside their projections [0, bound] (a bound of 0
 * leaves the projection off): mu1, vt1, vt2 are the model's mu1_hat(0), vartheta1_hat(0),
 * vartheta2_hat(0); b its b_hat(0) (3), which Params keeps at 0: here horizontal (b_hat' has no z
 * part, translational.py), inside the projection's disc ||b_hat|| <= b_hat_bound, and 0 with
 * lambda_b = 0 (the paper's law: nothing would update the constant it subtracts from (15)). */
const char *tpv_fmu_estimate_check(const tpv_snapshot *s, double mu1, double vt1, double vt2, const double *b,
                                   char *msg, size_t n) {
    const char *name[3] = {"mu1_hat", "vartheta1_hat", "vartheta2_hat"};
    const double est[3] = {mu1, vt1, vt2};
    const double bound[3] = {P(MU1_HAT_BOUND), P(VARTHETA1_HAT_BOUND), P(VARTHETA2_HAT_BOUND)};
    int i;
    for (i = 0; i < 3; ++i) {
        if (bound[i] > 0 && est[i] > bound[i]) {
            snprintf(msg, n, "%s(0) = %.17g must be <= %s_bound = %.17g (the projection keeps the estimate in "
                     "[0, bound] from a start inside)", name[i], est[i], name[i], bound[i]);
            return msg;
        }
    }
    if (b[2] != 0.0) {
        snprintf(msg, n, "b_hat(0) z = %.17g must be 0 (the integral action is horizontal: nothing updates b_hat's "
                 "z, a constant vertical push)", b[2]);
        return msg;
    }
    if (P(LAMBDA_B) == 0.0 && (b[0] != 0.0 || b[1] != 0.0)) {
        snprintf(msg, n, "b_hat(0) = (%.17g, %.17g, 0) must be 0 with lambda_b = 0 (the paper's law: nothing "
                 "updates the constant it subtracts from (15))", b[0], b[1]);
        return msg;
    }
    if (!(hypot(b[0], b[1]) <= P(B_HAT_BOUND))) {
        snprintf(msg, n, "||b_hat(0)|| = %.17g must be <= b_hat_bound = %.17g (the projection keeps b_hat in its "
                 "disc from a start inside)", hypot(b[0], b[1]), P(B_HAT_BOUND));
        return msg;
    }
    return NULL;
}

#undef P

/* ---------------------------------------------------------------- common functions */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)n; (void)categories;
    if (bad_state(c, "fmi2SetDebugLogging", ST_ANY)) return fmi2Error;
    c->logging = loggingOn ? 1 : 0;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    tpv_instance *c;
    tpv_instance probe;
    (void)fmuResourceLocation; (void)visible;
    if (!functions) return NULL;
    memset(&probe, 0, sizeof probe);                 /* for the messages before allocation */
    probe.cb = *functions;
    snprintf(probe.name, sizeof probe.name, "%s", instanceName ? instanceName : "?");
    if (!instanceName || !instanceName[0]) {
        log_line(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: instanceName must not be empty");
        return NULL;
    }
#ifdef TPV_FMU_CS
    if (fmuType != fmi2CoSimulation) {
        log_line(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: %s is a co-simulation FMU", TPV_FMU_IDENTIFIER);
        return NULL;
    }
#else
    if (fmuType != fmi2ModelExchange) {
        log_line(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: %s is a model-exchange FMU", TPV_FMU_IDENTIFIER);
        return NULL;
    }
#endif
    if (!fmuGUID || strcmp(fmuGUID, TPV_FMU_GUID) != 0) {
        log_line(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: GUID %s does not match this binary's %s",
                 fmuGUID ? fmuGUID : "(null)", TPV_FMU_GUID);
        return NULL;
    }
    c = functions->allocateMemory ? (tpv_instance *)functions->allocateMemory(1, sizeof *c)
                                  : (tpv_instance *)calloc(1, sizeof *c);
    if (!c) {
        log_line(&probe, fmi2Error, "logStatusError", "fmi2Instantiate: out of memory");
        return NULL;
    }
    *c = probe;
    c->logging = loggingOn ? 1 : 0;
    c->type = fmuType;
    c->state = ST_INSTANTIATED;
    reset_values(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c) return;
    if (c->cb.freeMemory) c->cb.freeMemory(c);
    else free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (bad_state(c, "fmi2SetupExperiment", ST_INSTANTIATED)) return fmi2Error;
    if (!isfinite(startTime)) return fail(c, "fmi2SetupExperiment: startTime %s%s is not finite", "", "");
    c->s.time = startTime;
    c->s.last_successful_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2EnterInitializationMode", ST_INSTANTIATED)) return fmi2Error;
    c->state = ST_INIT;
    c->s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    char msg[512] = "";
    if (bad_state(c, "fmi2ExitInitializationMode", ST_INIT)) return fmi2Error;
    if (tpv_model_check(&c->s, msg, sizeof msg)) return fail(c, "fmi2ExitInitializationMode: %s%s", msg, "");
    tpv_model_start(&c->s);
#ifdef TPV_FMU_CS
    c->state = ST_STEP;
#else
    c->state = ST_EVENT;
#endif
    c->s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2Terminate", ST_RUNNING)) return fmi2Error;
    c->state = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c) return fmi2Error;
    c->state = ST_INSTANTIATED;
    reset_values(c);
    return fmi2OK;
}

/* ---------------------------------------------------------------- getting and setting */

static int bad_vr(tpv_instance *c, const char *function, fmi2ValueReference vr, fmi2ValueReference lo,
                  fmi2ValueReference n) {
    char what[64];
    if (vr >= lo && vr - lo < n) return 0;
    snprintf(what, sizeof what, "%u", (unsigned)vr);
    fail(c, "%s: no variable of this type has value reference %s", function, what);
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    fmi2Status st;
    if (bad_state(c, "fmi2GetReal", ST_ANY)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(c, "fmi2GetReal: %s%s is NULL", "vr or value", "");
    for (k = 0; k < nvr; ++k)
        if (bad_vr(c, "fmi2GetReal", vr[k], 0, TPV_N_REAL)) return fmi2Error;
    st = calculate(c);
    for (k = 0; k < nvr; ++k) value[k] = c->s.r[vr[k]];
    return st == fmi2Error ? fmi2Error : fmi2OK;      /* a discarded evaluation still defines the outputs */
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    if (bad_state(c, "fmi2GetInteger", ST_ANY)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(c, "fmi2GetInteger: %s%s is NULL", "vr or value", "");
    for (k = 0; k < nvr; ++k)
        if (bad_vr(c, "fmi2GetInteger", vr[k], TPV_N_REAL, TPV_N_INT)) return fmi2Error;
    if (calculate(c) == fmi2Error) return fmi2Error;
    for (k = 0; k < nvr; ++k) value[k] = c->s.i[vr[k] - TPV_N_REAL];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)vr; (void)value;
    if (bad_state(c, "fmi2GetBoolean", ST_ANY)) return fmi2Error;
    return nvr ? fail(c, "fmi2GetBoolean: %s has no Boolean variables%s", TPV_FMU_IDENTIFIER, "") : fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)vr; (void)value;
    if (bad_state(c, "fmi2GetString", ST_ANY)) return fmi2Error;
    return nvr ? fail(c, "fmi2GetString: %s has no String variables%s", TPV_FMU_IDENTIFIER, "") : fmi2OK;
}

/* Whether variable k may be set now, and whether v is acceptable; logs the reason. */
static int refuse_real(tpv_instance *c, fmi2ValueReference k, double v) {
    const tpv_real_var *var = &tpv_reals[k];
    char value[48], range[160];
    snprintf(value, sizeof value, "%s = %.17g", var->name, v);
    switch (var->kind) {
        case TPV_CALCULATED:
            fail(c, "fmi2SetReal: %s is calculated by the FMU and cannot be set%s", var->name, "");
            return 1;
        case TPV_PARAMETER:
        case TPV_STATE:           /* start values (initial="exact"), set before initialization ends */
            if (!(c->state & (ST_INSTANTIATED | ST_INIT))) {
                fail(c, "fmi2SetReal: %s can only be set before fmi2ExitInitializationMode%s", var->name, "");
                return 1;
            }
            break;
        default:
            break;
    }
    if (!isfinite(v)) {
        fail(c, "fmi2SetReal: %s is not finite%s", value, "");
        return 1;
    }
    if (v < var->lo || v > var->hi || (var->lo_open && v <= var->lo)) {
        if (var->lo_open && isinf(var->hi)) snprintf(range, sizeof range, "must be > %.17g", var->lo);
        else if (isinf(var->hi)) snprintf(range, sizeof range, "must be >= %.17g", var->lo);
        else if (isinf(var->lo)) snprintf(range, sizeof range, "must be <= %.17g", var->hi);
        else snprintf(range, sizeof range, "must lie in %s%.17g, %.17g]", var->lo_open ? "(" : "[", var->lo, var->hi);
        fail(c, "fmi2SetReal: %s is out of range: %s", value, range);
        return 1;
    }
    return 0;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    if (bad_state(c, "fmi2SetReal", ST_INSTANTIATED | ST_INIT | ST_RUNNING)) return fmi2Error;
    if (nvr > 0 && (!vr || !value)) return fail(c, "fmi2SetReal: %s%s is NULL", "vr or value", "");
    for (k = 0; k < nvr; ++k)                       /* all or nothing */
        if (bad_vr(c, "fmi2SetReal", vr[k], 0, TPV_N_REAL) || refuse_real(c, vr[k], value[k])) return fmi2Error;
    for (k = 0; k < nvr; ++k) c->s.r[vr[k]] = value[k];
    if (nvr) c->s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)vr; (void)value;
    if (bad_state(c, "fmi2SetInteger", ST_ANY)) return fmi2Error;
    return nvr ? fail(c, "fmi2SetInteger: the Integer variables of %s are outputs%s", TPV_FMU_IDENTIFIER, "") : fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)vr; (void)value;
    if (bad_state(c, "fmi2SetBoolean", ST_ANY)) return fmi2Error;
    return nvr ? fail(c, "fmi2SetBoolean: %s has no Boolean variables%s", TPV_FMU_IDENTIFIER, "") : fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)vr; (void)value;
    if (bad_state(c, "fmi2SetString", ST_ANY)) return fmi2Error;
    return nvr ? fail(c, "fmi2SetString: %s has no String variables%s", TPV_FMU_IDENTIFIER, "") : fmi2OK;
}

/* ---------------------------------------------------------------- FMU state */

typedef struct {
    int magic;
    int size;
    tpv_state state;
    tpv_snapshot s;
} tpv_saved;

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    tpv_instance *c = (tpv_instance *)comp;
    tpv_saved *p;
    if (bad_state(c, "fmi2GetFMUstate", ST_ANY & ~ST_ERROR)) return fmi2Error;
    if (!FMUstate) return fail(c, "fmi2GetFMUstate: %s%s is NULL", "FMUstate", "");
    p = (tpv_saved *)*FMUstate;
    if (!p) {
        p = c->cb.allocateMemory ? (tpv_saved *)c->cb.allocateMemory(1, sizeof *p) : (tpv_saved *)calloc(1, sizeof *p);
        if (!p) return fail(c, "fmi2GetFMUstate: out of memory%s%s", "", "");
    }
    p->magic = SERIAL_MAGIC;
    p->size = (int)sizeof *p;
    p->state = c->state;
    p->s = c->s;
    *FMUstate = p;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    tpv_instance *c = (tpv_instance *)comp;
    const tpv_saved *p = (const tpv_saved *)FMUstate;
    if (!c) return fmi2Error;
    if (!p || p->magic != SERIAL_MAGIC || p->size != (int)sizeof *p)
        return fail(c, "fmi2SetFMUstate: %s%s is not a state of this FMU", "FMUstate", "");
    c->state = p->state;
    c->s = p->s;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c) return fmi2Error;
    if (FMUstate && *FMUstate) {
        if (c->cb.freeMemory) c->cb.freeMemory(*FMUstate);
        else free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)FMUstate;
    if (!c || !size) return fmi2Error;
    *size = sizeof(tpv_saved);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c) return fmi2Error;
    if (!FMUstate || !serializedState || size != sizeof(tpv_saved))
        return fail(c, "fmi2SerializeFMUstate: %s%s (expected the size from fmi2SerializedFMUstateSize)", "bad arguments", "");
    memcpy(serializedState, FMUstate, sizeof(tpv_saved));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    tpv_instance *c = (tpv_instance *)comp;
    tpv_saved probe;
    if (!c) return fmi2Error;
    if (!serializedState || !FMUstate || size != sizeof(tpv_saved))
        return fail(c, "fmi2DeSerializeFMUstate: %s%s", "bad arguments", "");
    memcpy(&probe, serializedState, sizeof probe);
    if (probe.magic != SERIAL_MAGIC || probe.size != (int)sizeof probe)
        return fail(c, "fmi2DeSerializeFMUstate: %s%s", "not a serialized state of this FMU", "");
    if (!*FMUstate) {
        *FMUstate = c->cb.allocateMemory ? c->cb.allocateMemory(1, sizeof probe) : calloc(1, sizeof probe);
        if (!*FMUstate) return fail(c, "fmi2DeSerializeFMUstate: out of memory%s%s", "", "");
    }
    memcpy(*FMUstate, &probe, sizeof probe);
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail((tpv_instance *)comp, "fmi2GetDirectionalDerivative: %s%s", "not provided "
                "(providesDirectionalDerivative=\"false\")", "");
}

/* ---------------------------------------------------------------- co-simulation */

#ifdef TPV_FMU_CS
#define CS_ONLY(c, f) 0
#else
#define CS_ONLY(c, f) (fail((c), "%s: %s is a model-exchange FMU", (f), TPV_FMU_IDENTIFIER), 1)
#endif

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((tpv_instance *)comp, "fmi2SetRealInputDerivatives: %s%s", "not supported (canInterpolateInputs=\"false\")", "");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail((tpv_instance *)comp, "fmi2GetRealOutputDerivatives: %s%s", "not supported (maxOutputDerivativeOrder=\"0\")", "");
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (bad_state(c, "fmi2DoStep", ST_STEP) || CS_ONLY(c, "fmi2DoStep")) return fmi2Error;
#ifdef TPV_FMU_CS
    {
        char msg[512] = "", a[64], b[64];
        fmi2Status st;
        const double t = c->s.time;
        if (!(fabs(currentCommunicationPoint - t) <= 1e-9 * (1.0 + fabs(t)))) {
            snprintf(a, sizeof a, "%.17g", currentCommunicationPoint);
            snprintf(b, sizeof b, "%.17g", t);
            return fail(c, "fmi2DoStep: currentCommunicationPoint = %s s, expected the FMU's time %s s", a, b);
        }
        if (!(communicationStepSize > 0)) {
            snprintf(a, sizeof a, "%.17g", communicationStepSize);
            return fail(c, "fmi2DoStep: communicationStepSize = %s s must be > 0%s", a, "");
        }
        if (c->s.terminated) {
            log_line(c, fmi2Discard, "logStatusDiscard", "fmi2DoStep: the model asked to terminate at t = %.17g s", t);
            return fmi2Discard;
        }
        st = tpv_model_do_step(&c->s, communicationStepSize, msg, sizeof msg);
        if (st == fmi2Error) return fail(c, "fmi2DoStep: %s%s", msg, "");
        c->s.dirty = 1;
        if (st == fmi2Discard) {
            c->s.terminated = 1;
            c->s.last_successful_time = t;
            log_line(c, fmi2Discard, "logStatusDiscard", "fmi2DoStep: %s", msg);
            return fmi2Discard;
        }
        c->s.time = t + communicationStepSize;
        c->s.last_successful_time = c->s.time;
        return fmi2OK;
    }
#else
    (void)currentCommunicationPoint; (void)communicationStepSize;
    return fmi2Error;
#endif
}

fmi2Status fmi2CancelStep(fmi2Component comp) {
    return fail((tpv_instance *)comp, "fmi2CancelStep: %s%s", "the FMU never runs a step asynchronously", "");
}

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c || !value || CS_ONLY(c, "fmi2GetStatus")) return fmi2Error;
    if (s != fmi2DoStepStatus) return fmi2Discard;
    *value = c->s.terminated ? fmi2Discard : fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c || !value || CS_ONLY(c, "fmi2GetRealStatus")) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = c->s.last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    tpv_instance *c = (tpv_instance *)comp;
    if (!c || !value || CS_ONLY(c, "fmi2GetBooleanStatus")) return fmi2Error;
    if (s != fmi2Terminated) return fmi2Discard;
    *value = c->s.terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value) {
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

/* ---------------------------------------------------------------- model exchange */

#ifdef TPV_FMU_ME
#define ME_ONLY(c, f) 0
#else
#define ME_ONLY(c, f) (fail((c), "%s: %s is a co-simulation FMU", (f), TPV_FMU_IDENTIFIER), 1)
#endif

fmi2Status fmi2EnterEventMode(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2EnterEventMode", ST_EVENT | ST_CONT) || ME_ONLY(c, "fmi2EnterEventMode")) return fmi2Error;
    c->state = ST_EVENT;
    return fmi2OK;
}

fmi2Status fmi2NewDiscreteStates(fmi2Component comp, fmi2EventInfo *info) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2NewDiscreteStates", ST_EVENT) || ME_ONLY(c, "fmi2NewDiscreteStates")) return fmi2Error;
    if (!info) return fail(c, "fmi2NewDiscreteStates: %s%s is NULL", "fmi2EventInfo", "");
    info->newDiscreteStatesNeeded = fmi2False;
    info->terminateSimulation = c->s.terminated ? fmi2True : fmi2False;
    info->nominalsOfContinuousStatesChanged = fmi2False;
    info->valuesOfContinuousStatesChanged = fmi2False;
    info->nextEventTimeDefined = fmi2False;
    info->nextEventTime = 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2EnterContinuousTimeMode", ST_EVENT) || ME_ONLY(c, "fmi2EnterContinuousTimeMode"))
        return fmi2Error;
    c->state = ST_CONT;
    return fmi2OK;
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component comp, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (bad_state(c, "fmi2CompletedIntegratorStep", ST_CONT) || ME_ONLY(c, "fmi2CompletedIntegratorStep"))
        return fmi2Error;
    if (!enterEventMode || !terminateSimulation)
        return fail(c, "fmi2CompletedIntegratorStep: %s%s is NULL", "enterEventMode or terminateSimulation", "");
    *enterEventMode = fmi2False;
    *terminateSimulation = fmi2False;
#ifdef TPV_FMU_ME
    {
        char msg[512] = "";
        if (tpv_model_left_domain(&c->s, msg, sizeof msg)) {
            c->s.terminated = 1;
            *terminateSimulation = fmi2True;
            log_line(c, fmi2Discard, "logStatusDiscard", "t = %.17g s: %s", c->s.time, msg);
        }
    }
#endif
    return fmi2OK;
}

fmi2Status fmi2SetTime(fmi2Component comp, fmi2Real time) {
    tpv_instance *c = (tpv_instance *)comp;
    if (bad_state(c, "fmi2SetTime", ST_EVENT | ST_CONT) || ME_ONLY(c, "fmi2SetTime")) return fmi2Error;
    if (!isfinite(time)) return fail(c, "fmi2SetTime: %s%s is not finite", "time", "");
    c->s.time = time;
    c->s.dirty = 1;
    return fmi2OK;
}

#ifndef TPV_N_STATES
#define TPV_N_STATES 0
#define TPV_VR_STATES 0
#define TPV_VR_DERIVATIVES 0
#endif

static int bad_nx(tpv_instance *c, const char *function, size_t nx) {
    char a[32];
    if (nx == (size_t)TPV_N_STATES) return 0;
    snprintf(a, sizeof a, "%lu", (unsigned long)nx);
    fail(c, "%s: nx = %s, expected the number of continuous states", function, a);
    return 1;
}

fmi2Status fmi2SetContinuousStates(fmi2Component comp, const fmi2Real x[], size_t nx) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    if (bad_state(c, "fmi2SetContinuousStates", ST_EVENT | ST_CONT) || ME_ONLY(c, "fmi2SetContinuousStates")
        || bad_nx(c, "fmi2SetContinuousStates", nx)) return fmi2Error;
    if (nx && !x) return fail(c, "fmi2SetContinuousStates: %s%s is NULL", "x", "");
    for (k = 0; k < nx; ++k)
        if (!isfinite(x[k])) {
            char v[96];
            snprintf(v, sizeof v, "%s = %.17g", tpv_reals[TPV_VR_STATES + k].name, x[k]);
            return fail(c, "fmi2SetContinuousStates: %s is not finite%s", v, "");
        }
    for (k = 0; k < nx; ++k) c->s.r[TPV_VR_STATES + k] = x[k];
    c->s.dirty = 1;
    return fmi2OK;
}

fmi2Status fmi2GetDerivatives(fmi2Component comp, fmi2Real derivatives[], size_t nx) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    fmi2Status st;
    if (bad_state(c, "fmi2GetDerivatives", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
        || ME_ONLY(c, "fmi2GetDerivatives") || bad_nx(c, "fmi2GetDerivatives", nx)) return fmi2Error;
    if (nx && !derivatives) return fail(c, "fmi2GetDerivatives: %s%s is NULL", "derivatives", "");
    st = calculate(c);
    if (st == fmi2Error) { c->state = ST_ERROR; return fmi2Error; }
    for (k = 0; k < nx; ++k) derivatives[k] = c->s.r[TPV_VR_DERIVATIVES + k];
    for (k = 0; k < nx; ++k)
        if (!isfinite(derivatives[k])) {
            log_line(c, fmi2Discard, "logStatusDiscard", "fmi2GetDerivatives: der(%s) = %.17g at t = %.17g s "
                     "is not finite", tpv_reals[TPV_VR_STATES + k].name, derivatives[k], c->s.time);
            return fmi2Discard;
        }
    return st;
}

fmi2Status fmi2GetEventIndicators(fmi2Component comp, fmi2Real eventIndicators[], size_t ni) {
    tpv_instance *c = (tpv_instance *)comp;
    (void)eventIndicators;
    if (bad_state(c, "fmi2GetEventIndicators", ST_INIT | ST_EVENT | ST_CONT | ST_TERMINATED)
        || ME_ONLY(c, "fmi2GetEventIndicators")) return fmi2Error;
    return ni ? fail(c, "fmi2GetEventIndicators: %s%s", "the model has no event indicators", "") : fmi2OK;
}

fmi2Status fmi2GetContinuousStates(fmi2Component comp, fmi2Real x[], size_t nx) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    if (bad_state(c, "fmi2GetContinuousStates", ST_ANY) || ME_ONLY(c, "fmi2GetContinuousStates")
        || bad_nx(c, "fmi2GetContinuousStates", nx)) return fmi2Error;
    if (nx && !x) return fail(c, "fmi2GetContinuousStates: %s%s is NULL", "x", "");
    for (k = 0; k < nx; ++k) x[k] = c->s.r[TPV_VR_STATES + k];
    return fmi2OK;
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component comp, fmi2Real x_nominal[], size_t nx) {
    tpv_instance *c = (tpv_instance *)comp;
    size_t k;
    if (bad_state(c, "fmi2GetNominalsOfContinuousStates", ST_ANY) || ME_ONLY(c, "fmi2GetNominalsOfContinuousStates")
        || bad_nx(c, "fmi2GetNominalsOfContinuousStates", nx)) return fmi2Error;
    if (nx && !x_nominal) return fail(c, "fmi2GetNominalsOfContinuousStates: %s%s is NULL", "x_nominal", "");
    for (k = 0; k < nx; ++k) x_nominal[k] = 1.0;
    return fmi2OK;
}
