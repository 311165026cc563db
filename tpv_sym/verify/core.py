"""The machinery of the verifier: the closed-loop context, the sampler, and the checks.

Every check is built on the expressions the package itself computes
(closed_loop.controller_expressions, plant.plant_rhs), differentiated exactly with
CasADi along the closed-loop vector field:

    D(e) = de/dz . z',   z = [x, xc, ref],   z' = [plant(x, T, Gamma, b, d), xc_dot, ref_dot]

with ref_dot = [v_d, a_d, j_d, snap, psi_d', psi_d'', psi_d'''].  The reference
values, their fourth derivative ``snap`` (and psi_d''' of the yaw extension), the disturbances b, d and the true m, J are free symbols, so
an identity checked here holds for any reference and disturbance, not only
Section 5's.  Claims are then evaluated at random points of the theorem's domain.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import casadi as ca
import numpy as np

from .. import interrupt
from ..checks import finite
from ..errors import ParameterError
from ..model.closed_loop import controller_expressions
from ..layout import NPAR, NREF, NX, NXC, PAR, REF, X, XC
from ..params.core import Params
from ..model.plant import plant_rhs
from ..model.sampled import sampled_expressions

__all__ = ["KAPPA_LOW", "kappa_range", "kappa_fractions", "TOL_IDENTITY", "TOL_INEQUALITY", "MISPRINT_MIN", "TOL_MP",
           "MP_POINTS", "METHODS", "STATUSES", "fmt_residual", "Entry", "Context", "Sampler", "Checker"]

TOL_IDENTITY = 1e-9     # relative residual counted as rounding
TOL_INEQUALITY = 1e-10  # relative slack counted as rounding for an inequality
MISPRINT_MIN = 1e-4     # a printed form "leaves a residual far from rounding" above this
TOL_MP = 1e-20          # relative residual counted as rounding at interval.MP_PREC (113) bits
MP_POINTS = 4           # sample points evaluated at high precision per identity
METHODS = ("sample", "interval", "both")
STATUSES = ("holds", "misprint", "violated", "inconsistent", "not checkable")


def fmt_residual(r: float) -> str:
    """A residual for reading: rounding-level values as a bound, so that the text does not
    change with the last bits of a libm or NumPy version (the JSON keeps the exact value)."""
    if abs(r) < 1e-9:
        return "|r| < 1e-9"
    return f"{r:.3g}"


@dataclass
class Entry:
    equation: str
    claim: str
    method: str          # "symbolic" | "mp-identity" | "sampled-identity" | "sampled-inequality" |
    #                      "interval-proof" | "argument" | "none"
    status: str          # one of STATUSES
    residual: float
    samples: int
    note: str = ""
    certificate: dict | None = None   # interval proof / high-precision evaluation, see interval.py
    witness: dict | None = None       # the point of a violation, re-evaluated
    covers: list = field(default_factory=list)   # paper items, see coverage.items_of
    rests_on: list = field(default_factory=list)  # entries an argument rests on (verify.settle: holds only while they do)

    def to_dict(self):
        return asdict(self)


class Context:
    """Symbols of the closed loop and the derivative D along it."""

    def __init__(self, params: Params | None = None):
        # the paper's law exactly; a degenerate set (a zero, negative or NaN gain) is refused here, as
        # the CLI refuses it, instead of giving non-finite samples every check would have to read
        if params is not None and not isinstance(params, Params):     # a dict: one line, not an AttributeError
            raise ParameterError("params", f"must be a Params (Params.from_dict for a dict), got {type(params).__name__}")
        self.params = (params or Params(nu_eps=0.0)).validate()
        self.x = ca.SX.sym("x", NX)
        self.xc = ca.SX.sym("xc", NXC)
        self.ref = ca.SX.sym("ref", NREF)
        self.snap = ca.SX.sym("snap", 3)
        self.b = ca.SX.sym("b", 3)
        self.d = ca.SX.sym("d", 3)
        self.m = ca.SX.sym("m")
        self.J = ca.SX.sym("J", 3)
        self.par = ca.SX.sym("par", NPAR)
        # constants of the proof that the law does not know: delta1, delta2 of (21),
        # vartheta1, vartheta2 of (48)-(49), mu1 of (35) (set per sample by the checks)
        self.k = ca.SX.sym("k", 5)
        self.psi_dddot = ca.SX.sym("psi_dddot")     # psi_d''' of the yaw extension (verify/yaw.py)
        self.inputs = [self.x, self.xc, self.ref, self.snap, self.b, self.d, self.m, self.J, self.par, self.k,
                       self.psi_dddot]
        self.input_names = ["x", "xc", "ref", "snap", "b", "d", "m", "J", "par", "k", "psi_dddot"]

        self.P = PAR.split(self.par)
        self.s = X.split(self.x)
        self.c = XC.split(self.xc)
        self.r = REF.split(self.ref)
        e = controller_expressions(self.x, self.xc, self.ref, self.par)
        self.e = e
        g = self.P["g"]
        plant_par = ca.vertcat(self.m, self.J, g)
        self.x_dot = plant_rhs(self.x, e["T"], e["Gamma"], ca.vertcat(self.b, self.d), plant_par)
        self.xc_dot = e["xc_dot"]
        self.ref_dot = ca.vertcat(self.r["v_d"], self.r["a_d"], self.r["j_d"], self.snap,
                                  self.r["psi_d_dot"], self.r["psi_d_ddot"], self.psi_dddot)
        self._z = ca.vertcat(self.x, self.xc, self.ref)
        self._z_dot = ca.vertcat(self.x_dot, self.xc_dot, self.ref_dot)
        self.theta = 1 / self.m                              # true 1/m
        self.theta_tilde = self.theta - e["theta_hat"]       # theta_tilde = theta_bar_tilde
        self._mutations = []                                 # (symbol, factor) of mutate_law

    def D(self, expr):
        """Exact time derivative of expr along the closed loop."""
        return ca.jtimes(expr, self._z, self._z_dot)

    def mutate_law(self, name: str, factor: float) -> "Context":
        """This context with the law (every controller expression, hence the closed loop) flying the
        controller parameter ``name`` scaled by ``factor``, while the claims keep the parameter as it
        is: a mutated law, which the verifier must refuse (tests/test_verify_mutations.py,
        examples/verify_mutations.py); sampled_step flies it too.  Returns self."""
        if not isinstance(name, str) or name not in dict(PAR.fields):
            raise ParameterError("name", f"must be a controller parameter (layout.CONTROLLER_PARAMS), got {name!r}")
        factor = finite("factor", factor)
        s = self.par[PAR.index(name)]
        self._mutations.append((s, factor))
        for k, v in list(self.e.items()):
            if isinstance(v, ca.SX):
                self.e[k] = ca.substitute(v, s, factor * s)
        self.xc_dot = self.e["xc_dot"]
        self.x_dot = ca.substitute(self.x_dot, s, factor * s)
        self._z_dot = ca.vertcat(self.x_dot, self.xc_dot, self.ref_dot)
        self.theta_tilde = self.theta - self.e["theta_hat"]
        return self


    def sampled_step(self, Ts):
        """The law's own sampled step (model/sampled.py) at this context's state with the period ``Ts``: a
        dict of xc_next and health, with the mutations of mutate_law applied as in the closed loop."""
        _, _, xc_next, health, _ = sampled_expressions(self.x, self.xc, self.ref, self.par, Ts)
        out = {"xc_next": xc_next, "health": health}
        for s, factor in self._mutations:
            out = {k: ca.substitute(v, s, factor * s) for k, v in out.items()}
        return out


KAPPA_LOW = 1e-6        # the sampler's lower end of kappa_i, relative to kappa_i(0): "near 0" of (0, kappa_i(0)]


def kappa_range(P, i):
    """(lo, hi) of kappa_i on the states the law reaches: (17), (31) only decrease kappa_i from kappa_i(0), down
    to 0 (lo = 0: the open end; kappa1_zero); with the variant's leak (kappa_i_leak > 0) kappa_i is pulled to
    kappa_i_target and never goes below the floor kappa_i_target - sigma_i/kappa_i_leak (entries '17, 31 (variant
    ...)'): lo = min(kappa_i(0), max(floor, 0)), hi = max(kappa_i(0), kappa_i_target)."""
    k0, leak = getattr(P, f"kappa{i}_0"), getattr(P, f"kappa{i}_leak")
    if leak > 0:
        target = getattr(P, f"kappa{i}_target")
        return min(k0, max(target - getattr(P, f"sigma{i}") / leak, 0.0)), max(k0, target)
    return 0.0, k0


def kappa_fractions(u, floor=0.0):
    """kappa_i/hi in (floor, 1] (``floor`` = lo/hi of kappa_range) from uniform draws ``u`` in [0, 1) (rows:
    samples), by the row's index: 0, 2 mod 4 uniform in (floor, 1]; 1 mod 4 log-uniform in [end, 1]; 3 mod 4 an
    end of the domain, 1 and ``end`` in turn, end = max(floor, KAPPA_LOW) (Sampler)."""
    u, floor = np.asarray(u, float), np.asarray(floor, float)
    end = np.maximum(floor, KAPPA_LOW)
    k = np.arange(len(u))[:, None] % 4
    ends = np.where((np.arange(len(u)) // 4 % 2 == 0)[:, None], 1.0, end)
    return np.where(k == 1, end ** u, np.where(k == 3, ends, floor + (1.0 - floor) * (1.0 - u)))


class Sampler:
    """Random points of the domain Theorem 1 assumes (Section 5 gains, nu_eps = 0).

    x: p, v in [-10, 10]^3 and [-5, 5]^3 m(/s) around the reference, Q uniform on S^3,
    omega in [-3, 3]^3 rad/s, and for a third of the points v set so that ||s1|| is 1e-5 .. 1e-1 (half of
    them) or 1e-2 .. 1e2 times kappa1 sigma1 (the other half): near the sliding surface, where Phi1 has its
    high gain, and in the layer where Phi1 (16) turns, whatever kappa1; u in [-3 Um, 3 Um]^3 (so |F_i| < Um, (9)).
    kappa_i in (0, kappa_i(0)], the set the law reaches: (17), (31) only decrease kappa_i from kappa_i(0), down
    to 0 (kappa1_zero; with the kappa leaks in [floor, kappa_i(0)] instead, kappa_range): half uniform in
    (0, kappa_i(0)], a quarter log-uniform in [KAPPA_LOW, 1] kappa_i(0) (near 0, where Phi1,
    Phi2 (16), (30) become steep and a false claim would hide), a quarter at the ends kappa_i(0) and
    KAPPA_LOW kappa_i(0) (``kappa_min``).  The estimates inside the sets the law keeps them in: theta_bar_hat in
    [-(B + eps), B + eps] ((6)-(8), Lemma 1 p1, and theta_clip's interval); mu1_hat in [0, mu1_hat_bound] and
    vartheta_i_hat in [0, vartheta_i_hat_bound] where the variant's projection is on (bound > 0), else
    [0, 50] and [0, 5] (the paper's laws only grow them from their start: no bound to respect); b_hat = 0
    while lambda_b = 0 (the paper's law keeps it there), else horizontal and uniform in the disc
    ||b_hat|| <= 1.1 b_hat_bound its projection keeps it in (drawn last).  Reference: p_d, v_d, j_d, snap in [-3, 3]^3,
    ||a_d|| <= Um - um1 (Assumption 2); psi_d, psi_d', psi_d'', psi_d''' in [-3, 3]
    (drawn last, so that the other draws do not depend on them).  ||b|| < um1 (Assumption 2), d in [-0.5, 0.5]^3 N m;
    true m in [1/14, 1/6] kg so that |theta_bar| <= B (Remark 1); J_i in [0.05, 1] kg m^2.
    k = (delta1, delta2, vartheta1, vartheta2, mu1) with delta_i in [0.01, 1] and
    vartheta_i, mu1 in [0, 20] (overridden where a check sets them as the paper defines).
    """

    def __init__(self, params: Params, n: int, seed: int = 0):
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError("samples", f"must be a whole number >= 1 (no sample is no evidence), got {n!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:     # NumPy's ValueError
            raise ParameterError("seed", f"must be a non-negative integer, got {seed!r}")
        rng = np.random.default_rng(seed)
        P = params
        self.n = n

        def box(lo, hi, k):
            return rng.uniform(lo, hi, (n, k))

        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        ref = np.c_[box(-3, 3, REF.slice("psi_d").start), np.zeros((n, 3))]
        a = rng.normal(size=(n, 3))
        a *= (rng.uniform(0, 1, (n, 1)) * (P.Um - P.um1)) / np.linalg.norm(a, axis=1, keepdims=True)
        ref[:, 6:9] = a
        b = rng.normal(size=(n, 3))
        b *= rng.uniform(0, 0.999 * P.um1, (n, 1)) / np.linalg.norm(b, axis=1, keepdims=True)
        x = np.c_[ref[:, 0:3] + box(-10, 10, 3), ref[:, 3:6] + box(-5, 5, 3), q, box(-3, 3, 3)]
        # A third of the points near the sliding surface s1 = v_tilde + k1 p_tilde ~ 0, where
        # Phi1 (16) has its high gain um1/(kappa1 sigma1): scales 1e-5 .. 1e-1.
        near = np.arange(n) % 3 == 0
        s1_dir, s1_exp = rng.normal(size=(n, 3)), rng.uniform(-5, -1, (n, 1))
        xc = np.c_[box(-3 * P.Um, 3 * P.Um, 3), box(0, 1, 2), box(0, 50, 1),
                   box(-(P.proj_B + P.proj_eps), P.proj_B + P.proj_eps, 1), box(0, 5, 2),
                   np.zeros((n, 3))]      # b_hat: 0, as the paper's law keeps it (lambda_b = 0)
        kap = XC.slice("kappa1").start, XC.slice("kappa2").start
        lo, hi = np.array([kappa_range(P, 1), kappa_range(P, 2)]).T
        xc[:, kap] = hi * kappa_fractions(xc[:, kap], lo / hi)
        self.kappa_min = np.maximum(lo, KAPPA_LOW * hi)
        # s1 near the surface: absolute scales, or relative to the layer width kappa1 sigma1 of Phi1 (16)
        scale = np.where((np.arange(n) % 6 == 3)[:, None], xc[:, kap[:1]] * P.sigma1 * 10 ** (s1_exp + 3),
                         10 ** s1_exp)
        p_tilde = x[:, 0:3] - ref[:, 0:3]
        x[near, 3:6] = (ref[:, 3:6] - P.k1 * p_tilde + s1_dir * scale)[near]
        # the projected estimates inside the sets their projections keep them in (the same draws scaled,
        # so that the paper's law sees the same points): a claim is judged only on states the law reaches
        for name, top in (("mu1_hat", 50.0), ("vartheta1_hat", 5.0), ("vartheta2_hat", 5.0)):
            bound = getattr(P, f"{name}_bound")
            if bound > 0:                 # proj_bounded: [0, bound] (projection.py, Lemma 1 p1)
                xc[:, XC.index(name)] *= bound / top
        theta_true = P.theta0 + rng.uniform(-P.proj_B, P.proj_B, n)
        self.values = [x, xc, ref, box(-3, 3, 3), b, box(-0.5, 0.5, 3), (1 / theta_true)[:, None],
                       box(0.05, 1, 3), np.tile(P.controller_vector(), (n, 1)),
                       np.c_[box(0.01, 1, 2), box(0, 20, 3)]]
        ref[:, REF.slice("psi_d").start:] = box(-3, 3, 3)
        self.values.append(box(-3, 3, 1))
        if P.lambda_b > 0:                # the integral action: b_hat horizontal, ||b_hat|| <= 1.1 b_hat_bound (6)-(8)
            r = 1.1 * P.b_hat_bound * np.sqrt(rng.uniform(0, 1, n))
            phi = rng.uniform(0, 2 * np.pi, n)
            xc[:, XC.slice("b_hat")] = np.c_[r * np.cos(phi), r * np.sin(phi), np.zeros(n)]
        self._at_projection_edges(P, rng)
        self._near_targets(P, rng)

    def _at_projection_edges(self, P, rng):
        """Rows 5 mod 6: every projected estimate at an edge of its projection (6)-(8), B or B + eps (from
        within 1e-12 to 1e-3 relative, a quarter exactly on it, B from both sides): theta_bar_hat (B =
        proj_B, eps = proj_eps), mu1_hat and vartheta_i_hat where their projection is on (B = bound/1.1, B +
        eps = bound), ||b_hat|| under the integral action (B = b_hat_bound, B + eps = 1.1 B).  Where
        varpi1 (7) switches on and where p1 acts: uniform draws come within 1e-6 of them once in 1e5."""
        n, xc = self.n, self.values[1]
        rows = np.flatnonzero(np.arange(n) % 6 == 5)
        if not rows.size:
            return

        def at_edges(B, eps):
            k = len(rows)
            outer = rng.uniform(0, 1, k) < 0.5                     # B + eps (only from inside) or B (both sides)
            t = np.where(rng.uniform(0, 1, k) < 0.25, 0.0, 10 ** rng.uniform(-12, -3, k))
            side = np.where(outer, -1.0, np.where(rng.uniform(0, 1, k) < 0.5, -1.0, 1.0))
            return np.where(outer, B + eps, B) * (1 + side * t)
        sign = np.where(rng.uniform(0, 1, len(rows)) < 0.5, -1.0, 1.0)
        xc[rows, XC.index("theta_bar_hat")] = sign * at_edges(P.proj_B, P.proj_eps)
        for name in ("mu1_hat", "vartheta1_hat", "vartheta2_hat"):
            bound = getattr(P, f"{name}_bound")
            if bound > 0:
                xc[rows, XC.index(name)] = at_edges(bound / 1.1, bound - bound / 1.1)
        if P.lambda_b > 0:
            phi = rng.uniform(0, 2 * np.pi, len(rows))
            r = at_edges(P.b_hat_bound, 0.1 * P.b_hat_bound)
            xc[rows, XC.slice("b_hat")] = np.c_[r * np.cos(phi), r * np.sin(phi), np.zeros(len(rows))]

    def _near_targets(self, P, rng):
        """s2 and Omega small, where the law's targets are: rows 1 mod 6 with ||s2|| from 1e-6 to 1 (half) or
        1e-2 to 1e2 times kappa2 sigma2 (Phi2's layer (30), half), rows 4 mod 6 with ||Omega|| from 1e-6 to
        1 rad/s, rows 0 mod 12 (already near s1 = 0) with both: near the target set s1 = s2 = Omega = 0.  u
        is set to give F = f_d + s2 with the law's own f_d (15) (rows where F would leave the saturation box
        |F_i| < Um keep their u), then omega to give Omega (affine in omega with slope 1: Omega = omega -
        R(Q_tilde) omega_d + c1 q_tilde, omega_d not depending on omega).  At the other samples ||s2|| and
        ||Omega|| are seldom below 0.1: a law wrong only near its targets shows here."""
        n = self.n
        i = np.arange(n)
        s2_rows, om_rows = (i % 6 == 1) | (i % 12 == 0), (i % 6 == 4) | (i % 12 == 0)
        if not (s2_rows.any() or om_rows.any()):
            return
        x, xc, ref, par = (ca.SX.sym(k, m) for k, m in (("x", NX), ("xc", NXC), ("ref", NREF), ("par", NPAR)))
        e = controller_expressions(x, xc, ref, par)
        f = ca.Function("targets", [x, xc, ref, par], [e["f_d"], e["Omega"]])
        X_, XC_, REF_, PAR_ = (self.values[k] for k in (0, 1, 2, 8))

        def law():
            fd, om = f.map(n, "serial")(X_.T, XC_.T, REF_.T, PAR_.T)
            return np.array(fd).T, np.array(om).T

        def directions():
            d = rng.normal(size=(n, 3))
            return d / np.linalg.norm(d, axis=1, keepdims=True)
        layer = XC_[:, XC.index("kappa2")] * P.sigma2
        scale = np.where(i % 2 == 0, 10 ** rng.uniform(-6, 0, n), layer * 10 ** rng.uniform(-2, 2, n))
        s2_t = directions() * scale[:, None]
        om_t = directions() * 10 ** rng.uniform(-6, 0, n)[:, None]
        # the errors of the s2 rows shrunk by 10^U(-3, 0) (keeping s1 = v_tilde + k1 p_tilde small where it was drawn
        # so): with ||v_tilde|| up to 5 m/s, k1 v_tilde alone takes f_d out of the saturation box |F_i| < Um, where
        # s2 cannot be small
        shrink = np.where(s2_rows, 10 ** rng.uniform(-3, 0, n), 1.0)[:, None]
        p_t, v_t = X_[:, X.slice("p")] - REF_[:, REF.slice("p_d")], X_[:, X.slice("v")] - REF_[:, REF.slice("v_d")]
        s1_off = v_t + P.k1 * p_t
        X_[:, X.slice("p")] = REF_[:, REF.slice("p_d")] + shrink * p_t
        X_[:, X.slice("v")] = REF_[:, REF.slice("v_d")] + np.where(
            (i % 3 == 0)[:, None], s1_off - P.k1 * shrink * p_t, shrink * v_t)
        fd, _ = law()
        F = fd + s2_t
        ok = s2_rows & np.all(np.abs(F) < P.Um * (1 - 1e-6), axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            XC_[ok, XC.slice("u")] = (P.Um * np.arctanh(F / P.Um))[ok]
        _, om = law()
        X_[om_rows, X.slice("omega")] += (om_t - om)[om_rows]

    def evaluate(self, ctx: Context, exprs):
        """Evaluate expressions (of ctx.inputs) at every sample: list of (n, size) arrays."""
        f = ca.Function("f", ctx.inputs, [ca.densify(ca.vec(e)) for e in exprs], {"cse": True})
        out = f.map(self.n, "serial")(*[v.T for v in self.values])
        out = out if isinstance(out, (list, tuple)) else [out]
        return [np.array(o).T for o in out]


def _rel(a, b):
    """|a - b| / max(1, |a|, |b|); non-finite values count as an infinite residual."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        r = np.abs(a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
    return np.where(np.isfinite(r), r, np.inf)


def _rel_global(a, b):
    """max |a - b| / max(|a|, |b|) over all samples: the size of an error relative to the quantity."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        scale = max(float(np.max(np.abs(a))), float(np.max(np.abs(b))), 1e-300)
        r = float(np.max(np.abs(a - b))) / scale
    return r if np.isfinite(r) else float("inf")


def _exceeds(w) -> bool:
    """Whether a witness's excess lhs > rhs stands: without a 113-bit value (the plain install) the
    float one stands; at 113 bits it is dismissed as rounding only where both sides are finite and
    lhs <= rhs (a NaN side is no evidence that the claim holds)."""
    if "lhs_mp" not in w:
        return True
    a, b = w["lhs_mp"], w["rhs_mp"]
    return not (np.isfinite(a) and np.isfinite(b) and a <= b)


def _excess(a, b):
    """Per sample (row), the worst relative excess of a over b; inf where a value is not finite."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        ex = (a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
    ex = np.where(np.isfinite(a) & np.isfinite(b), ex, np.inf)
    return np.nan_to_num(ex, nan=np.inf).reshape(len(a), -1).max(axis=1) if a.size else np.zeros(len(a))


def _pair(eq, lhs, rhs):
    """lhs and rhs of a claim as dense columns of one length: a scalar side is repeated to the other's
    length; a claim with no component, or sides of different lengths, is refused (ParameterError).
    Without this the 113-bit evaluation, which pairs the sides entry by entry, would compare only the
    first entries of a vector lhs against a scalar rhs."""
    lhs, rhs = ca.densify(ca.vec(ca.SX(lhs))), ca.densify(ca.vec(ca.SX(rhs)))
    n, m = lhs.numel(), rhs.numel()
    if n == 1 and m > 1:
        lhs = ca.repmat(lhs, m, 1)
    elif m == 1 and n > 1:
        rhs = ca.repmat(rhs, n, 1)
    elif n != m or n == 0:
        raise ParameterError(f"({eq})", f"a claim needs sides of one length (or a scalar side), at least 1: got {n} "
                             f"and {m} components")
    return lhs, rhs


def _structurally_zero(expr) -> bool:
    """CasADi decides expr == 0 (simplify, then is_zero); False means "not decided"."""
    try:
        return bool(ca.simplify(ca.densify(ca.SX(expr))).is_zero())
    except Exception:  # noqa: BLE001 - simplification is best effort
        return False


def _interval():
    """tpv_sym.verify.interval, which needs mpmath and python-flint (the `proof` extra)."""
    try:
        from . import interval
    except ImportError as exc:   # pragma: no cover - mpmath is in the test extra
        raise ParameterError("method", "the interval method and the 113-bit re-evaluation need mpmath and "
                             f"python-flint "
                             f"(pip install 'tpv_sym[proof]'): {exc}") from None
    return interval


class Checker:
    """Builds Entries from expressions; one Checker per report run.

    ``method``: "sample" (floating point at the sampler's points), "interval" (CasADi's
    symbolic zero test, else high-precision evaluation, for identities; the interval
    prover for the claims on boxes), or "both".  ``budget``: seconds per entry for the
    prover and the high-precision evaluation."""

    def __init__(self, ctx: Context, sampler: Sampler, method: str = "sample", budget: float = 30.0):
        if method not in METHODS:
            raise ParameterError("method", f"must be one of {', '.join(METHODS)}, got {method!r}")
        if isinstance(budget, bool) or not isinstance(budget, (int, float)) or not budget > 0:     # NaN: no limit
            raise ParameterError("budget", f"must be > 0 seconds, got {budget!r}")
        self.ctx, self.sampler, self.method, self.budget = ctx, sampler, method, budget
        self.sample = method in ("sample", "both")
        self.interval = method in ("interval", "both")

    def _residual(self, lhs, rhs):
        a, b = self.sampler.evaluate(self.ctx, [lhs, rhs])
        return float(np.max(_rel(a, b))) if a.size else 0.0, a, b

    @staticmethod
    def _unit_q(cols):
        """Project the sampled attitude Q = x[6:10] onto ||Q|| = 1 at full (mp) precision: the float
        samples are unit only to rounding, and (1b), (41), (50) hold on the unit sphere."""
        from mpmath import mp as _mp
        x = cols[0]
        n = _mp.sqrt(sum(v * v for v in x[6:10]))
        x[6:10] = [v / n for v in x[6:10]]
        return cols

    def _point(self, k, values=None):
        values = self.sampler.values if values is None else values
        return {n: np.asarray(v[k]).ravel().tolist() for n, v in zip(self.ctx.input_names, values)}

    def _mp(self, lhs, rhs, order, count=MP_POINTS):
        """Relative residual at the first ``count`` points of ``order`` at 113 bits (within the budget)."""
        interval = _interval()
        t0 = time.process_time()
        worst, done, at = 0.0, 0, None
        for k in order[:count]:
            interrupt.check()         # verify.run defers a signal to here (interrupt.guard)
            r = interval.mp_residual(self.ctx.inputs, self.sampler.values, lhs, rhs, [k], prep=self._unit_q)
            if at is None or r > worst:
                worst, at = max(worst, r), int(k)
            done += 1
            # past MP_POINTS, a residual beyond rounding decides (the remaining points can only confirm it)
            if time.process_time() - t0 > self.budget or (done >= MP_POINTS and worst > TOL_MP):
                break
        return {"mp_bits": interval.MP_PREC, "points": [int(k) for k in order[:done]], "mp_residual": worst,
                "worst_point": at, "seconds": round(time.process_time() - t0, 3)}

    def identity(self, eq, claim, lhs, rhs, note="", mp=True):
        """lhs == rhs at every sample; with the interval method also symbolically (CasADi's
        simplify to zero) or, where that does not decide, at 113-bit precision."""
        lhs, rhs = _pair(eq, lhs, rhs)
        res, a, b = self._residual(lhs, rhs)
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            res = float("inf")
        status = "holds" if res <= TOL_IDENTITY else "violated"
        if _structurally_zero(lhs - rhs):
            return Entry(eq, claim, "symbolic", "holds", res, self.sampler.n, note,
                         certificate={"symbolic": "simplify(lhs - rhs) is zero"})
        if not (self.interval and mp):
            return Entry(eq, claim, "sampled-identity", status, res, self.sampler.n, note,
                         witness=self._witness_identity(a, b, lhs, rhs) if status == "violated" else None)
        r = _rel(a, b).reshape(len(a), -1).max(axis=1) if a.size else np.zeros(0)
        order = list(np.argsort(-r, kind="stable"))           # the worst float points first
        # every sample whose float residual is beyond rounding must vanish at 113 bits, not only the worst few: the
        # worst may be rounding (cancellation at a large value) while a smaller one elsewhere is real
        bad = int(np.count_nonzero(r > TOL_IDENTITY))
        cert = self._mp(lhs, rhs, order, count=max(MP_POINTS, bad))
        unchecked = bad - sum(1 for k in cert["points"] if r[k] > TOL_IDENTITY)
        status = "holds" if cert["mp_residual"] <= TOL_MP and not unchecked else "violated"
        note = (f"{note} Not reduced to zero by CasADi's simplify; 113-bit evaluation at {len(cert['points'])} "
                f"points (Q projected onto the unit sphere at 113 bits): residual {cert['mp_residual']:.2g}.").strip()
        if unchecked and cert["mp_residual"] <= TOL_MP:
            note += (f" The float residual exceeds rounding at {bad} samples; {unchecked} of them were not re-checked "
                     "within the budget, so the float verdict stands.")
        witness = None
        if status == "violated":     # the point worst at 113 bits (not the worst float point, which may be rounding)
            witness = (self._witness(cert["worst_point"], lhs, rhs, a, b, excess=False)
                       if cert["mp_residual"] > TOL_MP else self._witness_identity(a, b, lhs, rhs))
        return Entry(eq, claim, "mp-identity", status, res, self.sampler.n, note, certificate=cert, witness=witness)

    def _witness_identity(self, a, b, lhs, rhs):
        r = _rel(a, b)
        k = int(np.unravel_index(np.argmax(r), r.shape)[0])
        return self._witness(k, lhs, rhs, a, b, excess=False)

    def _witness(self, k, lhs, rhs, a, b, excess=True, values=None, prog=None):
        """The sample k (of ``values``, default the sampler's) as a witness, with lhs and rhs re-evaluated
        at 113 bits on the instruction list (with the sample method and no mpmath, the plain install:
        the float values only); ``prog``: that instruction list, built once per claim."""
        values = self.sampler.values if values is None else values
        try:
            interval = _interval()
        except ParameterError:
            if self.interval:
                raise
            d = np.asarray(a[k], float).ravel() - np.asarray(b[k], float).ravel()
            j = int(np.argmax(d)) if excess else int(np.argmax(np.abs(d)))
            return {"sample": k, "component": j, "lhs": float(a[k].ravel()[j]), "rhs": float(b[k].ravel()[j]),
                    "point": self._point(k, values)}
        if prog is None:
            prog = interval.Program(ca.Function("w", self.ctx.inputs, [ca.densify(ca.vec(lhs)),
                                                                        ca.densify(ca.vec(rhs))]))
        la, lb = prog.mp([np.asarray(v[k]).ravel().tolist() for v in values], prep=self._unit_q)
        d = [float(x - y) for x, y in zip(la, lb)]
        j = int(np.argmax(d)) if excess else int(np.argmax(np.abs(d)))
        return {"sample": k, "component": j, "lhs": float(a[k].ravel()[j]), "rhs": float(b[k].ravel()[j]),
                "lhs_mp": float(la[j]), "rhs_mp": float(lb[j]), "mp_bits": interval.MP_PREC,
                "point": self._point(k, values)}

    def _confirm(self, lhs, rhs, a, b, values=None):
        """The first sample (worst float excess first) whose excess lhs > rhs stands at 113 bits
        (``_exceeds``), as (witness, None); or (None, reason) when every float excess vanishes at 113 bits
        (rounding).  Dismissing a violation needs every violating sample: the worst float one may be
        rounding while another is real.  When the budget runs out first, the last witness stands."""
        ex = _excess(a, b)
        bad = np.flatnonzero(ex > TOL_INEQUALITY)
        order = bad[np.argsort(-ex[bad], kind="stable")]
        prog, t0, w = None, time.process_time(), None
        try:
            interval = _interval()
            prog = interval.Program(ca.Function("w", self.ctx.inputs, [ca.densify(ca.vec(lhs)),
                                                                        ca.densify(ca.vec(rhs))]))
        except ParameterError:
            if self.interval:
                raise
        for done, k in enumerate(order):
            w = self._witness(int(k), lhs, rhs, a, b, values=values, prog=prog)
            if _exceeds(w):
                return w, None
            if time.process_time() - t0 > self.budget:
                w["unconfirmed"] = f"{done + 1} of {len(order)} float excesses re-checked within the budget, none confirmed"
                return w, None
            interrupt.check()
        return None, f"the float excess at {len(order)} sample{'s' if len(order) != 1 else ''} vanishes at 113 bits: rounding"

    def misprint(self, eq, claim, lhs, printed, corrected, note):
        """The printed form leaves a large residual and the corrected one a rounding-level one.

        ``printed`` and ``corrected`` are right-hand sides compared with ``lhs``, or
        (lhs, rhs) pairs where the correction is on the left (e.g. a Lyapunov function).
        With the interval method both ways are also evaluated at 113 bits."""
        interval = _interval() if self.interval else None
        lp, rp = _pair(eq, *(printed if isinstance(printed, tuple) else (lhs, printed)))
        lc, rc = _pair(eq, *(corrected if isinstance(corrected, tuple) else (lhs, corrected)))
        a, b = self.sampler.evaluate(self.ctx, [lp, rp])
        r_printed = _rel_global(a, b)
        # "holds" needs the printed form right at every sample (pointwise, as identity asks), not only
        # relative to the largest value over all samples
        r_pp = float(np.max(_rel(a, b))) if a.size else 0.0
        # "far from rounding": relative to the quantity's size, or at one sample (over kappa in (0, kappa(0)]
        # a quantity spans decades, and a printed form wrong where it is small is small relative to its largest)
        r_point = r_pp
        r_far = max(r_printed, r_point)
        r_corr, ac, bc = self._residual(lc, rc)
        cert = None
        method = "sampled-identity"
        if self.interval:
            def worst_first(u, v):
                r = _rel(u, v).reshape(len(u), -1).max(axis=1) if u.size else np.zeros(0)
                return list(np.argsort(-r, kind="stable"))
            cc, cp = self._mp(lc, rc, worst_first(ac, bc)), self._mp(lp, rp, worst_first(a, b))
            cert = {"mp_bits": interval.MP_PREC, "points": cc["points"], "mp_residual_corrected": cc["mp_residual"],
                    "points_printed": cp["points"], "mp_residual_printed": cp["mp_residual"]}
            r_corr = r_corr if cc["mp_residual"] <= TOL_MP else max(r_corr, 1.0)
            r_pp = r_pp if cp["mp_residual"] <= TOL_MP else max(r_pp, 1.0)
            method = "mp-identity"
        if r_corr <= TOL_IDENTITY and r_far >= MISPRINT_MIN:
            status = "misprint"
        elif r_pp <= TOL_IDENTITY:
            status = "holds"
        else:
            status = "violated"
        note = (f"{note} Printed form: residual {fmt_residual(r_printed)} (relative to the size of the "
                f"quantity), {fmt_residual(r_point)} at the worst sample; corrected form: residual "
                f"{fmt_residual(r_corr)}.")
        if cert:
            note += (f" At 113 bits: corrected {cert['mp_residual_corrected']:.2g}, printed "
                     f"{cert['mp_residual_printed']:.2g} (pointwise relative).")
        return Entry(eq, claim, method, status, r_corr if status == "misprint" else r_printed,
                     self.sampler.n, note.strip(), certificate=cert)

    def inequality(self, eq, claim, lhs, rhs, note="", points=None, label=""):
        """lhs <= rhs at every sample; residual = worst relative excess max((lhs - rhs)/scale).
        A violation keeps its worst sample as the witness, re-evaluated at 113 bits.  ``points``
        (witness.Points, named ``label``): explicit points beyond the samples where the claim is tried
        too; an excess there that stands at 113 bits makes the entry violated, with that witness."""
        lhs, rhs = _pair(eq, lhs, rhs)
        a, b = self.sampler.evaluate(self.ctx, [lhs, rhs])
        ex = _excess(a, b)
        res = float(np.max(ex)) if ex.size else 0.0
        status = "holds" if res <= TOL_INEQUALITY else "violated"
        witness = None
        if status == "violated":
            witness, rounding = self._confirm(lhs, rhs, a, b)
            if witness is None:
                status, note = "holds", f"{note} ({rounding})"
            elif "lhs_mp" not in witness:
                note = f"{note} (not re-checked at 113 bits: mpmath, the proof extra, is not installed)"
            elif "unconfirmed" in witness:
                note = f"{note} (violated in floating point; {witness['unconfirmed']})"
        refused = getattr(points, "refused", None) if points is not None else None
        if status == "violated" and refused:
            note = f"{note} ({refused}.)".strip()
        if status == "holds" and points is not None and points.n:
            a, b = points.evaluate(self.ctx, [lhs, rhs])
            w, _ = self._confirm(lhs, rhs, a, b, values=points.values)
            if w is None and refused:       # the points lost what they were built for: no evidence beyond the samples
                return Entry(eq, claim, "none", "not checkable", res, self.sampler.n,
                             f"{note} Holds at the samples and at {label}, but {refused}: the claim is not tried "
                             "where it has no slack.".strip())
            if w is None:
                note = f"{note} Also holds at {label}.".strip()
            else:
                if refused:
                    note = f"{note} ({refused}; they are closed-loop points all the same.)".strip()
                k = w["sample"]
                w["at"] = label
                return Entry(eq, claim, "sampled-inequality", "violated", float(_excess(a, b)[k]), self.sampler.n,
                             f"{note} Holds at the samples; fails at {label} (point {k}: lhs "
                             f"{w.get('lhs_mp', w['lhs']):.6g} > rhs {w.get('rhs_mp', w['rhs']):.6g}"
                             f"{' at 113 bits' if 'lhs_mp' in w else ''}).".strip(), witness=w)
        return Entry(eq, claim, "sampled-inequality", status, res, self.sampler.n, note, witness=witness)

    def misprint_inequality(self, eq, claim, lhs, printed, corrected, points, label, note=""):
        """The printed inequality lhs <= printed, against ``corrected``: the Entry of the derivation's
        form of the same inequality (an entry of its own).  Misprint when the printed form fails, at a
        sample or at ``points`` (witness.Points where the two right sides differ, ``label`` naming
        them; re-evaluated at 113 bits), while the corrected entry holds; violated when both fail."""
        e = self.inequality(eq, claim, lhs, printed, note, points=points, label=label)
        if e.status == "violated" and corrected.status == "holds":
            e.status = "misprint"
            e.note = f"{e.note} The derivation's form holds (entry '{corrected.equation}')."
        return e

    def beyond_samples(self, entry, lhs, rhs, family, label, radii=None):
        """A sampled inequality entry tried along a one-parameter ``family`` of closed-loop points
        (radius r -> witness.Points, e.g. witness.s2_family): the smallest r at which lhs <= rhs fails
        (grid, then bisection in floating point) goes into the note.  If the entry holds at the samples,
        the family's point at twice that r becomes the witness, re-evaluated at 113 bits, and the entry
        is violated; it stays as it was (with a note) if the family does not violate the claim or the
        113-bit values do not confirm it."""
        if entry.status not in ("holds", "violated") or not isinstance(self.sampler, Sampler) or self.sampler.n < 2:
            return entry
        lhs, rhs = _pair(entry.equation, lhs, rhs)
        radii = np.logspace(-1, 5, 61) if radii is None else np.asarray(radii, float)

        def excess(r):
            pts = family(np.atleast_1d(r))
            a, b = pts.evaluate(self.ctx, [lhs, rhs])
            with np.errstate(invalid="ignore", divide="ignore"):
                ex = (a - b) / np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
            return np.nan_to_num(ex, nan=np.inf).max(axis=1), pts, a, b

        ex, pts0, _, _ = excess(radii)
        out = self._along(entry, lhs, rhs, excess, ex, radii, label)
        if not pts0.refused:
            return out
        if out.status == "holds":             # the family cannot serve: no evidence beyond the samples
            return Entry(out.equation, out.claim, "none", "not checkable", out.residual, out.samples,
                         f"{out.note} Holds at the samples, but {pts0.refused}: the claim is not tried where "
                         "the samples do not reach.".strip(), certificate=out.certificate)
        out.note = f"{out.note} ({pts0.refused}; they are closed-loop points all the same.)".strip()
        return out

    def _along(self, entry, lhs, rhs, excess, ex, radii, label):
        """beyond_samples on the family's excess ``ex`` at ``radii`` (``excess``: r -> (ex, pts, a, b))."""
        bad = np.flatnonzero(ex > TOL_INEQUALITY)
        if not bad.size:
            entry.note = (f"{entry.note} Also holds along {label} for ||s2|| up to {radii[-1]:.3g}.").strip()
            return entry
        i = int(bad[0])
        lo, hi = (radii[i - 1] if i else 0.0), radii[i]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if excess(mid)[0][0] > TOL_INEQUALITY:
                hi = mid
            else:
                lo = mid
        r_w = 2 * hi
        if entry.status == "violated":         # the sampled witness stands; the family adds the threshold
            entry.note = (f"{entry.note} Along {label} it fails for ||s2|| > {hi:.4g} (bisection in floating "
                          "point).").strip()
            return entry
        ex_w, pts, a, b = excess(r_w)
        w = self._witness(0, lhs, rhs, a, b, values=pts.values)
        if "lhs_mp" not in w:                 # the plain install: no 113-bit confirmation, the entry stands
            entry.note = (f"{entry.note} Along {label} it fails in floating point for ||s2|| > {hi:.4g}; not "
                          "confirmed at 113 bits (mpmath, the proof extra, is not installed).").strip()
            return entry
        if not _exceeds(w):
            entry.note = f"{entry.note} Along {label} the float excess at ||s2|| = {r_w:.4g} vanishes at 113 bits."
            return entry
        w.update({"family": label, "s2_norm": r_w, "threshold_s2_norm": hi})
        note = (f"{entry.note} Fails along {label} for ||s2|| > {hi:.4g} (bisection in floating point); the witness "
                f"is its point at ||s2|| = {r_w:.4g} (lhs {w['lhs_mp']:.6g} > rhs {w['rhs_mp']:.6g} at 113 bits).")
        return Entry(entry.equation, entry.claim, entry.method, "violated", float(ex_w[0]), entry.samples,
                     note.strip(), certificate=entry.certificate, witness=w)

    def proof(self, eq, claim, lhs, rhs, variables, box, *, names=None, tol=0.0, exclude=(), note="",
              max_boxes=20000, max_depth=60):
        """lhs <= rhs + tol for all the ``variables`` (scalar SX symbols of the claim itself, not of the
        closed loop) in ``box``, outside the ``exclude`` boxes: the interval prover (interval.prove)
        and/or uniform samples of the box.  A claim that cannot be decided as stated is refused
        (ParameterError): a tolerance that is not finite (NaN makes every comparison false, inf proves
        anything), a box that is not one finite interval lo <= hi per variable."""
        tol = finite(f"({eq}) tol", tol)
        if len(box) != len(variables):
            raise ParameterError(f"({eq}) box", f"has {len(box)} intervals for {len(variables)} variables")
        for lo_, hi_ in box:
            if not (finite(f"({eq}) box", lo_) <= finite(f"({eq}) box", hi_)):
                raise ParameterError(f"({eq}) box", f"interval [{lo_:g}, {hi_:g}] has lo > hi")
        lhs, rhs = _pair(eq, lhs, rhs)
        g = lhs - rhs
        x = ca.vertcat(*variables)
        names = names or [str(v) for v in variables]
        res, wit, status_s = 0.0, None, "holds"
        if self.sample:
            rng = np.random.default_rng(self.sampler.n)
            lo, hi = np.array([b[0] for b in box], float), np.array([b[1] for b in box], float)
            pts = lo + (hi - lo) * rng.uniform(size=(self.sampler.n, len(box)))
            keep = ~np.array([any(all(e[i][0] < p[i] < e[i][1] for i in range(len(box))) for e in exclude)
                              for p in pts], bool) if exclude else np.ones(len(pts), bool)
            pts = pts[keep]
        if self.sample and not len(pts):
            status_s = "not checkable"          # every sample excluded: no evidence either way
        elif self.sample:
            f = ca.Function("g", [x], [g, ca.densify(ca.vec(ca.SX(lhs))), ca.densify(ca.vec(ca.SX(rhs)))])
            gv, lv, rv = (np.array(o).reshape(-1, len(pts)).T for o in f.map(len(pts))(pts.T))
            with np.errstate(invalid="ignore", divide="ignore", over="ignore"):     # a non-finite side: res = inf below
                ex = (gv - tol) / np.maximum(1.0, np.maximum(np.abs(lv), np.abs(rv)))
            res = float(np.max(ex)) if ex.size else 0.0
            if not np.all(np.isfinite(gv)):
                res = float("inf")
            if res > TOL_INEQUALITY:
                status_s = "violated"
                k = int(np.argmax(np.nan_to_num(ex, nan=np.inf).max(axis=1)))
                wit = {"point": dict(zip(names, pts[k].tolist())), "g": float(np.max(gv[k])), "tol": tol}
        if not self.interval:
            if status_s == "not checkable":
                return Entry(eq, claim, "none", status_s, 0.0, 0, f"{note} Every sample of the box is excluded.".strip())
            return Entry(eq, claim, "sampled-inequality", status_s, res, self.sampler.n if self.sample else 0,
                         note.strip(), witness=wit)
        cert = _interval().prove(g, variables, box, tol=tol, exclude=exclude, names=names, budget=self.budget,
                              max_boxes=max_boxes, max_depth=max_depth)
        cd = cert.to_dict()
        n_s = self.sampler.n if self.sample else 0
        if cert.status == "proved" and status_s == "violated":
            note = f"{note} {self._rounding_only(eq, g, x, wit, tol)}"
        if cert.status == "proved":
            return Entry(eq, claim, "interval-proof", "holds", res, n_s, f"{note} {cert.summary()}.".strip(),
                         certificate=cd)
        if cert.status == "counterexample":
            wit = {"point": cert.point, "g": cert.value, "tol": tol, "rechecked": "float64 and interval"}
            return Entry(eq, claim, "interval-proof", "violated", max(res, cert.value), n_s,
                         f"{note} {cert.summary()}.".strip(), certificate=cd, witness=wit)
        if self.sample and status_s != "not checkable":   # undecided: the sampled verdict stands, labelled as such
            return Entry(eq, claim, "sampled-inequality", status_s, res, n_s,
                         f"{note} Interval method: {cert.summary()}.".strip(), certificate=cd, witness=wit)
        return Entry(eq, claim, "none", "not checkable", res, 0, f"{note} Interval method: {cert.summary()}.".strip(),
                     certificate=cd)

    @staticmethod
    def _rounding_only(eq, g, x, wit, tol):
        """A proved box with a sampled float violation: consistent only if the violation is float
        rounding, i.e. the rigorous enclosure of g at that very point is <= tol.  Anything else
        is a fault of the verifier (interval.Inconsistent), never silently overridden."""
        interval = _interval()
        p = [float(v) for v in wit["point"].values()]
        enc = interval.Program(ca.Function("g", [x], [g])).ball([p])[0]
        ub = max(float(v.upper()) if v.is_finite() else float("inf") for v in enc)   # float(): nearest double
        if any(not (v.is_finite() and v.upper() <= tol) for v in enc):
            raise interval.Inconsistent(f"({eq}): the interval prover proved the box, but at the sampled point "
                                        f"{wit['point']} g = {wit['g']:.6g} in floating point, and its rigorous "
                                        f"enclosure there (300-bit arb) reaches {ub:.6g}, not <= tol {tol:g}: "
                                        "not rounding")
        return (f"The sampled float excess g = {wit['g']:.3g} at {wit['point']} is rounding: the rigorous "
                f"300-bit enclosure there is <= tol {tol:g}.")

    def statement(self, eq, claim, status, note, method="argument", witness=None, rests_on=()):
        """An entry decided by a stated argument (or not checkable, with the reason); ``rests_on``: the equations
        of the entries the argument uses, which must hold for it to (verify.settle, after every group ran)."""
        assert status in STATUSES, status
        return Entry(eq, claim, method if status != "not checkable" else "none", status, 0.0, 0, note,
                     witness=witness, rests_on=[rests_on] if isinstance(rests_on, str) else list(rests_on))
