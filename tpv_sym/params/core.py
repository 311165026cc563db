"""Parameters: every constant of Section 5 under the paper's symbols.

``Params()`` is the Section 5 scenario.  ``Params.load(path)`` reads a TOML or
JSON file whose keys are a subset of the field names (missing keys keep their
Section 5 value); ``validate()`` checks Theorem 1's sign conditions and the
projection bounds and raises ``ParameterError`` naming the parameter.

um1 is not given in the paper.  Theorem 1 (with Assumption 2) needs
sup||b|| < um1 and um1 + sup||v_d'|| <= Um < g; for Section 5,
sup||b|| = 0.260 m/s^2 over [0, 100] s (0.269 is the componentwise bound) and
sup||v_d'|| = 2/pi^2 = 0.203 m/s^2, so um1 must lie in (0.27, 9.297].  The
default um1 = 1 sits well inside: about four times the disturbance bound, so
Phi1 (16) can cancel b(t) with margin once kappa1 has decayed, while the
steady-state demand ||f_d|| <= um1 + ||v_d'|| stays far below the saturation
Um = 9.5 of F (9), leaving F room to correct transients.  See tpv_sym/params/README.md for the
measured effect of other values.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

import numpy as np

from ..errors import ParameterError
from ..layout import CONTROLLER_PARAMS, NPAR, NPLANT_PAR, NXC, PLANT_PAR, XC, pack_loop
from . import vehicles
from .fields import DECLARATIONS, POSITIVE_RULE
from .assumptions import check_assumption2, check_mass_interval

__all__ = ["Params", "ParameterError", "POSITIVE"]


# Gains and constants the paper requires strictly positive (Theorem 1, (6)-(8), (17), (31), (44)-(47)).
POSITIVE = tuple(name for name, d in DECLARATIONS.items() if d.rule is POSITIVE_RULE)


@dataclass
class Params:
    # physics (Section 5): unknown to the controller
    g: float = 9.8                                  # m/s^2
    m: float = 0.1                                  # kg
    J: tuple = (0.25, 0.15, 0.3)                    # kg m^2, diagonal
    # virtual control (9)-(31)
    Um: float = 9.5                                 # "uM" in Sec. 5, saturation of F
    um1: float = 1.0                                # not in the paper: see module docstring
    k1: float = 4.0
    k2: float = 1.0
    k3: float = 8.0
    lambda1: float = 0.1
    lambda2: float = 0.01
    sigma1: float = 0.01
    sigma2: float = 0.01
    lambda_theta: float = 2.0
    lambda_mu1: float = 1.0
    epsilon: float = 5.0                            # um2 = mu1_hat + epsilon
    # attitude (43)-(47)
    c1: float = 1.0
    c2: float = 1.0
    kq: float = 5.0
    lambda_vartheta1: float = 0.01
    lambda_vartheta2: float = 0.1
    # mass estimate and projection (6)-(8), (38)
    theta0: float = 10.0
    proj_B: float = 4.0
    proj_eps: float = 0.1
    proj_delta: float = 1.0                         # delta-bar of (8)
    proj_n: float = 1.0
    # smoothing of the sign term (45); 0 is the paper's law exactly
    nu_eps: float = 1e-3
    # 0: the paper's attitude law; 1: tpv_sym's shortest-rotation variant (attitude.py)
    shortest_rotation: float = 0.0
    # 0: the paper's extraction (64), heading implied by the tilt; 1: tpv_sym's yaw
    # extension, Q_d turned by the reference's psi_d about the thrust axis (extraction.py)
    yaw_tracking: float = 0.0
    # 1, 1: the paper's scalar gains c1, c2 of (43)-(44); else tpv_sym's per-axis extension, the
    # body z (yaw) entries of C1 = c1 diag(1, 1, c1_yaw_ratio), C2 = c2 diag(1, 1, c2_yaw_ratio) (attitude.py)
    c1_yaw_ratio: float = 1.0
    c2_yaw_ratio: float = 1.0
    # 0: the paper's adaptive laws; > 0: tpv_sym's robustness variants (params/variants.py):
    # leaks of kappa1, kappa2 toward kappa(0) in (17), (31) (kappa bounded away from 0 for ever)
    # and sigma-modification of (37), (46), (47) (estimates bounded under measurement noise)
    kappa1_leak: float = 0.0
    kappa2_leak: float = 0.0
    mu1_leak: float = 0.0
    vartheta1_leak: float = 0.0
    vartheta2_leak: float = 0.0
    # 0: the paper's law; > 0: tpv_sym's integral action, b_hat estimates the constant part of b(t)
    # and is subtracted in (15), projected onto ||b_hat|| <= b_hat_bound (translational.py)
    lambda_b: float = 0.0
    b_hat_bound: float = 1.0
    # 0: b_hat' ungated; > 0: tpv_sym's gate r of the integral action, b_hat' scaled by
    # r/sqrt(r^2 + 2 V1T) (translational.py)
    b_hat_gate: float = 0.0
    # 0: the paper's (38); 1: tpv_sym's gate of the mass estimate, theta_bar_hat' scaled by the same
    # r/sqrt(r^2 + 2 V1T) as b_hat' (the Lyapunov function of the gate then covers (38); translational.py)
    theta_gate: float = 0.0
    # 0: the paper's law; > 0: tpv_sym's projection of the estimate onto [0, bound] (projection.py)
    mu1_hat_bound: float = 0.0
    vartheta1_hat_bound: float = 0.0
    vartheta2_hat_bound: float = 0.0
    # 0: the paper's law; > 0: tpv_sym's smooth dead-zone of the adaptation at this noise level
    s2_dead_zone: float = 0.0
    Omega_dead_zone: float = 0.0
    # 0: the paper's law; 1: tpv_sym's sampled projection, the Euler step of (38) clipped to the
    # interval [-(B + eps), B + eps] that Lemma 1 p1 keeps in continuous time (model/sampled.py)
    theta_clip: float = 0.0
    # 0, 0: the paper's law; > 0: tpv_sym's drag extension, a known linear drag -D_ned v_ned of the
    # velocity in the paper's inertial frame (NED), D_ned = diag(drag_ned_xy, drag_ned_xy, drag_ned_z)
    # [1/s], compensated for the reference: f_d (15) + D_ned v_d, w (29) + D_ned v_d' (translational.py)
    drag_ned_xy: float = 0.0
    drag_ned_z: float = 0.0
    # 0: the gate b_hat_gate as it is; in (0, 1]: tpv_sym's floor of the gate, rho_min + (1 - rho_min) rho
    # on b_hat' and (with theta_gate) on (38), Gamma_f' of Gamma_f = rho_min V1T + (1 - rho_min) Gamma
    # (translational.py)
    b_hat_gate_floor: float = 0.0
    # initial estimates (Section 5); the paper's mu2_hat(0) = 5 is used by no law
    u0: tuple = (0.0, 0.0, 0.0)                     # F(0) = f(u0); not given in the paper
    kappa1_0: float = 1.0
    kappa2_0: float = 2.0
    mu1_hat0: float = 5.0
    theta_bar_hat0: float = -1.0
    vartheta1_hat0: float = 0.1
    vartheta2_hat0: float = 0.1
    # not a parameter: {name: (value, reason)} of Params.for_vehicle, kept by replace() and
    # written to params.json beside the parameters (to_dict() holds the parameters only)
    derivation: dict | None = dataclasses.field(default=None, compare=False, repr=False)

    def __post_init__(self):
        # Python API strictness: J / u0 as a list, tuple or NumPy array, and NumPy
        # scalars (np.float32, np.int64, ...) are accepted and stored as tuples / floats;
        # anything else is left for validate() to name.
        for f in _fields(self):
            v = getattr(self, f.name)
            if f.name in ("J", "u0"):
                if isinstance(v, (list, tuple, np.ndarray)) and np.ndim(v) == 1:
                    v = tuple(_as_real(x) for x in v)
            else:
                v = _as_real(v)
            object.__setattr__(self, f.name, v)

    # ---- the par entries that are not fields of their own -------------------
    @property
    def kappa1_target(self) -> float:
        """The target of the kappa1 leak (par kappa1_target, variant kappa1_leak): kappa1(0)."""
        return self.kappa1_0

    @property
    def kappa2_target(self) -> float:
        """The target of the kappa2 leak (par kappa2_target, variant kappa2_leak): kappa2(0)."""
        return self.kappa2_0

    @property
    def b_hat0(self) -> tuple:
        """b_hat(0) of the integral action (variant lambda_b): 0 (the paper's law keeps b_hat at 0)."""
        return (0.0, 0.0, 0.0)

    # ---- conversion -------------------------------------------------------
    def controller_vector(self) -> np.ndarray:
        """par[NPAR] in the order of layout.CONTROLLER_PARAMS."""
        v = np.array([float(getattr(self, n)) for n in CONTROLLER_PARAMS])
        assert v.size == NPAR
        return v

    def plant_vector(self) -> np.ndarray:
        """plant_par = [m, J1, J2, J3, g] (layout.PLANT_PAR)."""
        v = np.zeros(NPLANT_PAR)
        v[PLANT_PAR.slice("m")] = self.m
        v[PLANT_PAR.slice("J")] = self.J
        v[PLANT_PAR.slice("g")] = self.g
        return v

    def loop_vector(self, dist_scale: float = 1.0) -> np.ndarray:
        """p = [par, plant_par, dist_scale] (layout.LOOP_PAR), the runtime parameters of the
        closed loop that every backend compiles."""
        return np.array(pack_loop(par=self.controller_vector(), plant_par=self.plant_vector(),
                                  dist_scale=dist_scale))

    def xc0(self) -> np.ndarray:
        """The initial controller state xc(0) (layout.XC)."""
        v = np.zeros(NXC)
        v[XC.slice("u")] = self.u0
        for name in ("kappa1", "kappa2", "mu1_hat", "theta_bar_hat", "vartheta1_hat", "vartheta2_hat"):
            v[XC.index(name)] = getattr(self, name + ("_0" if name.startswith("kappa") else "0"))
        return v

    def to_dict(self) -> dict:
        """The parameters by name (J, u0 as lists); not the derivation."""
        return {f.name: (list(v) if isinstance(v, tuple) else v)
                for f in _fields(self) for v in (getattr(self, f.name),)}

    def replace(self, **changes) -> "Params":
        return dataclasses.replace(self, **changes)

    @classmethod
    def presets(cls) -> list[str]:
        """Names of the shipped presets (tpv_sym/params/presets/*.toml); 'section5' is the paper's values."""
        return sorted(p.name[:-5] for p in resources.files("tpv_sym.params.presets").iterdir() if p.name.endswith(".toml"))

    @classmethod
    def preset(cls, name: str) -> "Params":
        """The shipped preset ``name`` (see presets(); each file's header says how it was found)."""
        names = cls.presets()
        if name not in names:
            raise ParameterError("preset", f"unknown preset {name!r} (known: {', '.join(names)})")
        return cls.load_text(resources.files("tpv_sym.params.presets").joinpath(f"{name}.toml").read_text(), ".toml",
                             f"preset {name}")

    @classmethod
    def load_text(cls, text: str, suffix: str, what: str = "params", base: "Params | None" = None) -> "Params":
        """Parse TOML (``suffix == ".toml"``) or JSON text of overrides; ``what`` names the source in errors."""
        if suffix == ".toml":
            try:
                data = tomllib.loads(text)
            except tomllib.TOMLDecodeError as e:
                raise ParameterError("params", f"{what} is not valid TOML: {e}") from None
            except RecursionError:
                raise ParameterError("params", f"{what}: values nested too deeply to read") from None
        else:
            data = read_json(text, what, "params")
        if not isinstance(data, dict):
            raise ParameterError("params", f"{what} must hold a table/object of name = value overrides, "
                                 f"got a {type(data).__name__}")
        derivation = None
        if "params" in data and isinstance(data["params"], dict):
            derivation = data.get("derivation")      # a params.json written by `tpv-sym simulate`
            data = data["params"]
        p = cls.from_dict(data, base=base)
        return p.replace(derivation=derivation) if isinstance(derivation, dict) else p

    @classmethod
    def from_dict(cls, d: dict, base: "Params | None" = None) -> "Params":
        """Parameters from a dict of overrides: of the Section 5 values, or of ``base``."""
        if not isinstance(d, dict):
            raise ParameterError("params", f"must be a dict of name: value overrides, got {type(d).__name__} "
                                 f"{d!r:.60}")
        names = {f.name for f in _fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ParameterError(unknown[0], f"unknown parameter (known: {', '.join(sorted(names))})")
        kw = {}
        for k, v in d.items():
            if k in ("J", "u0"):
                if not isinstance(v, (list, tuple, np.ndarray)) or np.ndim(v) != 1 or len(v) != 3:
                    raise ParameterError(k, f"must be a list of 3 numbers, got {v!r}")
                v = tuple(_number(k, x) for x in v)
            else:
                v = _number(k, v)
            kw[k] = v
        return dataclasses.replace(base, **kw) if base is not None else cls(**kw)

    @classmethod
    def load(cls, path, base: "Params | None" = None) -> "Params":
        """Read a .toml or .json file of parameter overrides (of Section 5, or of ``base``)."""
        path = Path(path)
        kind = path.suffix.lower()
        if kind not in (".toml", ".json"):
            raise ParameterError("params", f"{path}: expected a .toml or .json file")
        if path.is_dir():
            raise ParameterError("params", f"{path} is a directory, expected a .toml or .json file")
        if not path.is_file():
            if path.exists():            # a FIFO or a device: reading it could block or never end
                raise ParameterError("params", f"{path} is not a regular file (a FIFO, a device or a socket)")
            raise ParameterError("params", f"file not found: {path}")
        try:
            raw = path.read_bytes()
        except OSError as e:
            raise ParameterError("params", f"{path} cannot be read ({e.strerror})") from None
        try:
            text = raw.decode("utf-8-sig")        # a byte-order mark (Windows editors) is not a statement
        except UnicodeDecodeError:
            raise ParameterError("params", f"{path} is not UTF-8 text (a binary file?)") from None
        if not text.strip():
            raise ParameterError("params", f"{path} is empty (expected name = value overrides)")
        return cls.load_text(text, kind, str(path), base=base)

    @classmethod
    def for_vehicle(cls, mass, mass_uncertainty, J, max_thrust, sample_rate, motor_time_constant=None,
                    disturbance_bound=None, g: float = 9.81, yaw_axis_gains: bool | None = None,
                    endurance: float = 3600.0, **options) -> "Params":
        """Parameters derived for a real vehicle (tpv_sym/params/vehicles.py, which documents the
        further keyword ``options``, e.g. um_cap); ``.derivation`` holds every derived value with
        its reason."""
        fields, derivation = vehicles.derive(mass, mass_uncertainty, J, max_thrust, sample_rate,
                                             motor_time_constant, disturbance_bound, g, yaw_axis_gains, endurance,
                                             **options)
        return cls(**fields, derivation=derivation).validate()

    # ---- validation -------------------------------------------------------
    def validate(self, plant_mass: float | None = None, reference=None, disturbance=None,
                 horizon: float = 1000.0) -> "Params":
        """Raise ParameterError for the first violated condition; return self.

        Besides the sign and projection conditions: the projection interval theta0 +- proj_B
        must contain the plant's true 1/m (Lemma 1 p2, Remark 1), for ``plant_mass`` when
        given (a vehicle's measured mass) and for ``m``, the mass tpv_sym simulates; and,
        when a ``reference`` or a ``disturbance`` is given (the other defaulting to Section
        5's), Assumption 2 on [0, max(horizon, 1000 s)] (tpv_sym.params.assumptions)."""
        for f in _fields(self):
            val = getattr(self, f.name)
            vals = val if isinstance(val, tuple) else (val,)
            if f.name in ("J", "u0") and not isinstance(val, tuple):
                raise ParameterError(f.name, f"must be 3 numbers (a list, tuple or 1-D array), got {val!r}")
            if f.name in ("J", "u0") and len(vals) != 3:
                raise ParameterError(f.name, f"must have 3 entries, got {len(vals)}")
            for x in vals:
                if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                    raise ParameterError(f.name, f"must be a finite number, got {x!r}")
        for name, d in DECLARATIONS.items():           # each parameter's own rule (params/fields.py)
            if not d.rule.ok(getattr(self, name)):
                raise ParameterError(name, f"{d.rule.text}, got {getattr(self, name)}")
        if self.Um >= self.g:
            raise ParameterError("Um", f"Theorem 1 needs Um < g so that F != g zhat (65); got Um={self.Um} >= g={self.g}")
        lo = self.theta0 - (self.proj_B + self.proj_eps)
        if lo <= 0:
            name = self._changed("theta0", "proj_B", "proj_eps")
            raise ParameterError(
                name,
                f"the projection keeps |theta_bar_hat| <= proj_B + proj_eps = {self.proj_B + self.proj_eps:.6g} "
                f"(Lemma 1, p1), which lets theta_hat = theta0 + theta_bar_hat reach {lo:.6g} <= 0 and T (63) "
                f"become singular; need theta0 > proj_B + proj_eps (Remark 1), got theta0 = {self.theta0:.6g}")
        if abs(self.theta_bar_hat0) > self.proj_B:
            raise ParameterError("theta_bar_hat0", f"|theta_bar_hat(0)| = {abs(self.theta_bar_hat0)} must be "
                                 f"<= proj_B = {self.proj_B} (Lemma 1 starts inside the bound)")
        for est, bound in (("mu1_hat0", "mu1_hat_bound"), ("vartheta1_hat0", "vartheta1_hat_bound"),
                           ("vartheta2_hat0", "vartheta2_hat_bound")):
            if getattr(self, bound) > 0 and getattr(self, est) > getattr(self, bound):
                raise ParameterError(est, f"{est} = {getattr(self, est)} must be <= {bound} = {getattr(self, bound)} "
                                     "(the projection keeps the estimate in [0, bound] from a start inside)")
        check_mass_interval(self)
        if plant_mass is not None:
            check_mass_interval(self, plant_mass)
        if reference is not None or disturbance is not None:
            check_assumption2(self, reference, disturbance, horizon)
        return self

    def _changed(self, *names) -> str:
        """The first of ``names`` whose value differs from Section 5 (else the first): the
        parameter an error about a condition linking them should name."""
        default = Params()
        for n in names:
            if getattr(self, n) != getattr(default, n):
                return n
        return names[0]

    def check_assumption2(self, sup_b: float, sup_a_d: float, dist_scale: float = 1.0) -> None:
        """Assumption 2 / Theorem 1: sup||b|| < um1 and um1 + sup||v_d'|| <= Um.

        ``sup_b`` is the bound of the disturbance as simulated (already times ``dist_scale``);
        when um1 is the Section 5 value and the disturbance was scaled, the error names
        dist_scale, the input that broke the condition."""
        if not self.um1 > sup_b:
            if dist_scale != 1.0 and self.um1 == Params().um1:
                raise ParameterError("dist_scale", f"b(t) times {dist_scale:g} has sup||b(t)|| = {sup_b:.6g} >= "
                                     f"um1 = {self.um1:g}; Assumption 2 needs um1 > sup||b(t)|| "
                                     f"(lower dist_scale or raise um1)")
            raise ParameterError("um1", f"Assumption 2 needs um1 > sup||b(t)|| = {sup_b:.6g}; got um1={self.um1}")
        if self.um1 + sup_a_d > self.Um:
            name = self._changed("um1", "Um")
            raise ParameterError(name, f"Assumption 2 needs um1 + sup||v_d'(t)|| <= Um; got "
                                 f"{self.um1} + {sup_a_d:.6g} > Um={self.Um}")


def read_json(text: str, what: str, parameter: str = "params"):
    """json.loads(text), with every way a file can defeat the reader (invalid JSON, nesting
    deeper than the parser's recursion, an integer of more digits than Python converts) as
    one ParameterError naming ``parameter`` and ``what``; so is a key given twice in one object (JSON
    keeps the last silently: a file that sets k1 twice meant one of them; TOML refuses it too)."""
    def unique(pairs):
        seen = {}
        for k, v in pairs:
            if k in seen:
                raise ParameterError(parameter, f"{what}: key {k!r} is given twice in one object")
            seen[k] = v
        return seen
    try:
        return json.loads(text, object_pairs_hook=unique)
    except ParameterError:
        raise
    except RecursionError:
        raise ParameterError(parameter, f"{what}: values nested too deeply to read") from None
    except ValueError as e:           # JSONDecodeError, and the int digit limit of int()
        raise ParameterError(parameter, f"{what} is not valid JSON: {e}") from None


def _fields(p) -> list:
    """The dataclass fields that are parameters (all but ``derivation``)."""
    return [f for f in dataclasses.fields(p) if f.name != "derivation"]


def _as_real(v):
    """A NumPy scalar as a Python float (other values unchanged)."""
    if isinstance(v, (np.floating, np.integer)) and not isinstance(v, np.bool_):
        return float(v)
    return v


def _number(name, v):
    v = _as_real(v)
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(name, f"must be a number, got {v!r}")
    try:
        return float(v)
    except OverflowError:             # an integer beyond the range of a double (a 400-digit literal)
        raise ParameterError(name, f"must be a finite number, got an integer of {len(str(abs(v)))} "
                                   "digits") from None
