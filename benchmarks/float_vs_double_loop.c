/* The sampled closed loop of benchmarks/float_vs_double.py with either C build of the controller:
 * compile with -DTPV_FLOAT and generated/float/tpv_sampled.c, or without and generated/tpv_sampled.c,
 * together with the double generated/tpv_plant.c and tpv_reference.c.  At each sample t_k = k Ts:
 * ref = tpv_helix(t_k), the controller's tpv_sampled_step at (x(t_k), xc_k, ref) (the float build
 * fed p - p_d, v - v_d with p_d = v_d = 0, rounded to float), the command held over [t_k, t_k + Ts)
 * while the plant (1a)-(1b) with the Section 5 disturbance is integrated in double by one classical
 * RK4 step, the quaternion renormalised: the scheme of tpv_sym/sim/sampled_driver.c. */
#include <math.h>
#include <string.h>

#define NX 13
#define NXC 9
#define NREF 15

int tpv_plant(const double **arg, double **res, long long *iw, double *w, int mem);
int tpv_helix(const double **arg, double **res, long long *iw, double *w, int mem);
int tpv_section5_disturbance(const double **arg, double **res, long long *iw, double *w, int mem);
#ifdef TPV_FLOAT
typedef float ctrl_real;
#else
typedef double ctrl_real;
#endif
int tpv_sampled_step(const ctrl_real *x, ctrl_real *xc, const ctrl_real *ref, const ctrl_real *par, ctrl_real Ts,
                     ctrl_real *thrust, ctrl_real *torque, ctrl_real *telemetry);

static void plant(const double *pp, const double *x, double T, const double *G, const double *d, double *xd) {
  const double *arg[5] = {x, &T, G, d, pp};
  double *res[1] = {xd};
  tpv_plant(arg, res, 0, 0, 0);
}

static void disturbance(double t, double *d) {
  const double *arg[1] = {&t};
  double *res[1] = {d};
  tpv_section5_disturbance(arg, res, 0, 0, 0);
}

static void rk4(const double *pp, double t, double h, double *x, double T, const double *G, double *d0) {
  double k1[NX], k2[NX], k3[NX], k4[NX], y[NX], dm[6];
  int i;
  disturbance(t + 0.5 * h, dm);
  plant(pp, x, T, G, d0, k1);
  for (i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  plant(pp, y, T, G, dm, k2);
  for (i = 0; i < NX; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  plant(pp, y, T, G, dm, k3);
  for (i = 0; i < NX; ++i) y[i] = x[i] + h * k3[i];
  disturbance(t + h, d0);
  plant(pp, y, T, G, d0, k4);
  for (i = 0; i < NX; ++i) x[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

/* Rows of out (every out_every samples, row 0 at t = 0 before the first step): x[13], thrust,
 * torque[3] of the sample taken at that time.  Returns 0, or the first nonzero health code. */
int tpv_fvd_run(const double *par, const double *plant_par, const double *x0, const double *xc0, long n_samples,
                double Ts, int out_every, double *out) {
  double x[NX], ref[NREF], d[6], G[3], T;
  ctrl_real cx[NX], cxc[NXC], cref[NREF], cpar[64], cT, cG[3];
  long k;
  int i, health = 0, row = 0;
  memcpy(x, x0, sizeof x);
  for (i = 0; i < NXC; ++i) cxc[i] = (ctrl_real)xc0[i];
  for (i = 0; i < 64; ++i) cpar[i] = 0;
  for (i = 0; i < 28; ++i) cpar[i] = (ctrl_real)par[i];
  disturbance(0.0, d);
  for (k = 0; k < n_samples; ++k) {
    const double t = (double)k * Ts;
    const double *arg[1] = {&t};
    double *res[1] = {ref};
    tpv_helix(arg, res, 0, 0, 0);
#ifdef TPV_FLOAT
    for (i = 0; i < NX; ++i) cx[i] = (ctrl_real)(i < 6 ? x[i] - ref[i] : x[i]);
    for (i = 0; i < NREF; ++i) cref[i] = (ctrl_real)(i < 6 ? 0.0 : ref[i]);
#else
    for (i = 0; i < NX; ++i) cx[i] = x[i];
    for (i = 0; i < NREF; ++i) cref[i] = ref[i];
#endif
    health = tpv_sampled_step(cx, cxc, cref, cpar, (ctrl_real)Ts, &cT, cG, 0);
    if (health) return health;
    T = (double)cT;
    for (i = 0; i < 3; ++i) G[i] = (double)cG[i];
    if (k % out_every == 0) {
      memcpy(out + (size_t)row * 17, x, sizeof x);
      out[(size_t)row * 17 + 13] = T;
      for (i = 0; i < 3; ++i) out[(size_t)row * 17 + 14 + i] = G[i];
      ++row;
    }
    rk4(plant_par, t, Ts, x, T, G, d);
    {
      const double nq = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
      for (i = 6; i < 10; ++i) x[i] /= nq;
    }
  }
  return 0;
}
