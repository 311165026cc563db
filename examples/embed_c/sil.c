/* Software-in-the-loop run of the generated controller on the generated plant.
 *
 * The Section 5 scenario of Kabiri, Atrianfar & Menhaj (2017): the controller
 * tpv_controller is sampled at a fixed rate (1 kHz by default) and its outputs
 * held between samples (zero-order hold); its own state xc is advanced once per
 * sample, xc += Ts * xc_dot, as flight code would.  The plant tpv_plant is
 * integrated by fixed-step RK4 (--substeps steps per sample) with the Section 5
 * disturbances, and the quaternion is renormalised after each sample.  By default
 * nu_eps = 0: the paper's discontinuous sign term (45), which a sampled
 * controller can use.
 *
 * Writes a CSV with the columns of tpv-sym's trajectory.csv every --dt-out
 * seconds and prints the same summary as `tpv-sym simulate`.
 *
 *   sil [--t-final S] [--rate HZ] [--substeps N] [--nu-eps E] [--dt-out S]
 *       [--x0 v1,...,v13] [--out FILE]
 * Exit status 0 if the run reached t-final with finite states, 1 otherwise.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tpv_controller.h"
#include "tpv_params.h"
#include "tpv_plant.h"
#include "tpv_reference.h"

#define NREF TPV_NREF
#define NDIST 6

static long long iw[64];
static double w[64];

static void call(int (*f)(const double **, double **, long long *, double *, int),
                 const double **arg, double **res) {
  f(arg, res, iw, w, 0);  /* the generated functions use no work arrays (SZ_IW = SZ_W = 0) */
}

static void plant_rhs(double t, const double *x, double T, const double *G, const double *pp, double *xdot) {
  double dist[NDIST];
  const double *a0[1] = {&t};
  double *r0[1] = {dist};
  const double *arg[5] = {x, &T, G, dist, pp};
  double *res[1] = {xdot};
  call(tpv_section5_disturbance, a0, r0);
  call(tpv_plant, arg, res);
}

static void rk4(double t, double h, double *x, double T, const double *G, const double *pp) {
  double k1[TPV_NX], k2[TPV_NX], k3[TPV_NX], k4[TPV_NX], y[TPV_NX];
  int i;
  plant_rhs(t, x, T, G, pp, k1);
  for (i = 0; i < TPV_NX; ++i) y[i] = x[i] + 0.5 * h * k1[i];
  plant_rhs(t + 0.5 * h, y, T, G, pp, k2);
  for (i = 0; i < TPV_NX; ++i) y[i] = x[i] + 0.5 * h * k2[i];
  plant_rhs(t + 0.5 * h, y, T, G, pp, k3);
  for (i = 0; i < TPV_NX; ++i) y[i] = x[i] + h * k3[i];
  plant_rhs(t + h, y, T, G, pp, k4);
  for (i = 0; i < TPV_NX; ++i) x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static int parse_list(const char *s, double *v, int n) {
  int i;
  char *end;
  for (i = 0; i < n; ++i) {
    v[i] = strtod(s, &end);
    if (end == s) return 0;
    s = end;
    if (i < n - 1) {
      if (*s != ',') return 0;
      ++s;
    }
  }
  return *s == '\0';
}

int main(int argc, char **argv) {
  double t_final = 100.0, rate = 1000.0, dt_out = 0.01, nu_eps = 0.0;
  int substeps = 1, i, a;
  const char *out_path = "sil_trajectory.csv";
  double x[TPV_NX], xc[TPV_NXC], par[TPV_N_PAR], pp[TPV_NPLANT_PAR];
  double ref[NREF], T, G[3], xc_dot[TPV_NXC], F[3], Qd[4], wd[3];
  double Ts, t, min_k1, min_k2, err = 0.0, t_last_above = -1.0, t_prev_out = 0.0;
  long k, n_steps, out_every;
  int failed = 0;
  FILE *csv;

  memcpy(x, tpv_x0_default, sizeof x);
  memcpy(xc, tpv_xc0_default, sizeof xc);
  memcpy(par, tpv_par_default, sizeof par);
  memcpy(pp, tpv_plant_par_default, sizeof pp);
  for (a = 1; a < argc; ++a) {
    const char *v = a + 1 < argc ? argv[a + 1] : NULL;
    if (!v) { fprintf(stderr, "sil: %s needs a value\n", argv[a]); return 2; }
    if (!strcmp(argv[a], "--t-final")) t_final = atof(v);
    else if (!strcmp(argv[a], "--rate")) rate = atof(v);
    else if (!strcmp(argv[a], "--substeps")) substeps = atoi(v);
    else if (!strcmp(argv[a], "--nu-eps")) nu_eps = atof(v);
    else if (!strcmp(argv[a], "--dt-out")) dt_out = atof(v);
    else if (!strcmp(argv[a], "--out")) out_path = v;
    else if (!strcmp(argv[a], "--x0")) {
      if (!parse_list(v, x, TPV_NX)) { fprintf(stderr, "sil: --x0 needs 13 comma-separated numbers\n"); return 2; }
    } else { fprintf(stderr, "sil: unknown option %s\n", argv[a]); return 2; }
    ++a;
  }
  if (!(t_final > 0) || !(rate > 0) || substeps < 1 || !(dt_out > 0) || !(nu_eps >= 0)) {
    fprintf(stderr, "sil: need t-final > 0, rate > 0, substeps >= 1, dt-out > 0, nu-eps >= 0\n");
    return 2;
  }
  par[TPV_PAR_NU_EPS] = nu_eps;
  Ts = 1.0 / rate;
  n_steps = lround(t_final * rate);
  out_every = lround(dt_out * rate);
  if (out_every < 1) out_every = 1;
  csv = fopen(out_path, "w");
  if (!csv) { fprintf(stderr, "sil: cannot write %s\n", out_path); return 2; }
  fprintf(csv, "t,px,py,pz,vx,vy,vz,qx,qy,qz,qw,wx,wy,wz,ux,uy,uz,kappa1,kappa2,mu1_hat,thetabar_hat,"
               "vartheta1_hat,vartheta2_hat,bx_hat,by_hat,bz_hat,pdx,pdy,pdz,vdx,vdy,vdz,adx,ady,adz,jdx,jdy,jdz,psid,psid_dot,psid_ddot,"
               "Fx,Fy,Fz,T,Gx,Gy,Gz,qdx,qdy,qdz,qdw,wdx,wdy,wdz\n");
  min_k1 = xc[3];
  min_k2 = xc[4];
  for (k = 0; k <= n_steps; ++k) {
    const double *a_t[1];
    double *r_ref[1] = {ref};
    const double *a_c[4] = {x, xc, ref, par};
    double *r_c[3] = {&T, G, xc_dot};
    double *r_s[3] = {F, Qd, wd};
    double nq;
    t = k * Ts;
    a_t[0] = &t;
    call(tpv_helix, a_t, r_ref);
    call(tpv_controller, a_c, r_c);  /* sample: T, Gamma held until the next sample */
    err = sqrt((x[0] - ref[0]) * (x[0] - ref[0]) + (x[1] - ref[1]) * (x[1] - ref[1]) +
               (x[2] - ref[2]) * (x[2] - ref[2]));
    if (xc[3] < min_k1) min_k1 = xc[3];
    if (xc[4] < min_k2) min_k2 = xc[4];
    for (i = 0; i < TPV_NX; ++i) if (!isfinite(x[i])) failed = 1;
    for (i = 0; i < TPV_NXC; ++i) if (!isfinite(xc[i]) || !isfinite(xc_dot[i])) failed = 1;
    if (!isfinite(T) || !isfinite(G[0]) || !isfinite(G[1]) || !isfinite(G[2])) failed = 1;
    if (failed) break;
    if (k % out_every == 0) {
      call(tpv_controller_signals, a_c, r_s);
      fprintf(csv, "%.17g", t);
      for (i = 0; i < TPV_NX; ++i) fprintf(csv, ",%.17g", x[i]);
      for (i = 0; i < TPV_NXC; ++i) fprintf(csv, ",%.17g", xc[i]);
      for (i = 0; i < NREF; ++i) fprintf(csv, ",%.17g", ref[i]);
      fprintf(csv, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", F[0], F[1], F[2], T, G[0], G[1], G[2]);
      fprintf(csv, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", Qd[0], Qd[1], Qd[2], Qd[3], wd[0], wd[1], wd[2]);
      if (err >= 0.05) t_last_above = t;
      t_prev_out = t;
    }
    if (k == n_steps) break;
    for (i = 0; i < substeps; ++i) rk4(t + i * Ts / substeps, Ts / substeps, x, T, G, pp);
    nq = sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]);
    for (i = 6; i < 10; ++i) x[i] /= nq;
    for (i = 0; i < TPV_NXC; ++i) xc[i] += Ts * xc_dot[i];
  }
  fclose(csv);
  if (failed) {
    printf("status: failed (non-finite state or output at t = %.4g s)\n", t);
  } else if (t_last_above >= t_prev_out) {
    printf("status: not_converged\n||p~|| < 5 cm from t = never (does not stay below)\n");
  } else {
    printf("status: converged\n||p~|| < 5 cm from t = %.2f s on\n",
           t_last_above < 0 ? 0.0 : t_last_above + out_every * Ts);
  }
  printf("final ||p~||: %.3g m at t = %.4g s\n", err, t);
  printf("min kappa1: %.6g   min kappa2: %.6g\n", min_k1, min_k2);
  printf("final theta_hat: %.6g 1/kg (true 1/m = %.6g)\n", par[TPV_PAR_THETA0] + xc[6], 1.0 / pp[0]);
  printf("controller: %.0f Hz, zero-order hold; plant: RK4, %d substep(s); nu_eps = %g\n", rate, substeps, nu_eps);
  return failed ? 1 : 0;
}
