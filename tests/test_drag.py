"""The drag extension (Params drag_ned_xy, drag_ned_z; model/translational.py): off in Params(), the
documented terms in the law, the same in the generated C, derived from RotorPy's own drag model."""
import ctypes
import shutil

import casadi as ca
import numpy as np
import pytest

from tpv_sym import Controller, ParameterError, Params
from tpv_sym.layout import PAR, REF, X, XC
from tpv_sym.model import translational as tr
from tpv_sym.model.closed_loop import controller_function
from tpv_sym.model.reference import helix
from tpv_sym.params.variants import is_paper_law
from tpv_sym.sim.run import initial_state

from c_build import compile_shared

DRAG = {"drag_ned_xy": 0.75, "drag_ned_z": 1.8}
VEHICLE = dict(mass=0.044, mass_uncertainty=0.2, J=(3.3e-5, 3.6e-5, 5.9e-5), max_thrust=1.56, sample_rate=200.0,
               motor_time_constant=0.05)


def _law(P, x, xc, ref):
    """translational_law's f_d, w at one point (numbers)."""
    out = tr.translational_law(ca.DM(x[X.slice("p")]), ca.DM(x[X.slice("v")]),
                               {k: ca.DM(v) for k, v in REF.split(ref).items()},
                               {k: ca.DM(v) for k, v in XC.split(xc).items()}, _par(P))
    return {k: np.array(ca.evalf(out[k])).ravel() for k in ("f_d", "w", "s2")}


def _par(P):
    return PAR.split(ca.DM(P.controller_vector()))


@pytest.fixture
def point():
    rng = np.random.default_rng(3)
    x = rng.normal(size=X.size)
    x[6:10] /= np.linalg.norm(x[6:10])
    xc = Params().xc0()
    ref = rng.normal(size=REF.size) * 2
    return x, xc, ref


def test_params_default_is_without_drag_and_the_extension_is_a_departure():
    assert (Params().drag_ned_xy, Params().drag_ned_z) == (0.0, 0.0)
    assert not is_paper_law(Params(**DRAG)) and is_paper_law(Params())
    with pytest.raises(ParameterError) as e:
        Params(drag_ned_z=-0.1).validate()
    assert e.value.parameter == "drag_ned_z"


def test_the_law_adds_the_references_drag_to_f_d_and_its_derivative_to_w(point):
    """f_d (15) + D_ned v_d and w (29) + D_ned v_d' besides w's own feedback on the changed s2: exactly these
    terms, D_ned = diag(xy, xy, z), and nothing at all where the reference is at rest (a hover flies as
    without the extension)."""
    x, xc, ref = point
    P0, P1 = Params(), Params(**DRAG)
    a, b = _law(P0, x, xc, ref), _law(P1, x, xc, ref)
    D = np.array([0.75, 0.75, 1.8])
    v_d, a_d = ref[REF.slice("v_d")], ref[REF.slice("a_d")]
    np.testing.assert_allclose(b["f_d"] - a["f_d"], D * v_d, rtol=1e-12, atol=1e-14)
    P = _par(P1)
    w_feedback = np.array(ca.evalf(tr.w_law(ca.DM(b["s2"]), ca.DM(x[X.slice("v")] - v_d), ca.DM(ref[REF.slice("j_d")]),
                                            xc[XC.index("kappa2")], xc[XC.index("mu1_hat")], P))).ravel()
    np.testing.assert_allclose(b["w"] - w_feedback, D * a_d, rtol=1e-12, atol=1e-14)
    assert np.all(np.abs(D * a_d) > 1e-3)
    rest = ref.copy()
    rest[REF.slice("v_d")] = rest[REF.slice("a_d")] = 0.0
    f = controller_function()
    args = [x, xc, rest]
    for u, v in zip(f(*args, P0.controller_vector()), f(*args, P1.controller_vector())):
        assert np.array_equal(np.array(u), np.array(v))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_generated_sampled_step_flies_the_drag_term_as_python(tmp_path):
    """generated/tpv_sampled.c (par with the two drag entries) against the Python Controller on the helix, whose
    v_d, a_d are never 0: equal to 1e-12, and different from the same step without the drag (not vacuous)."""
    fn = ctypes.CDLL(str(compile_shared(tmp_path))).tpv_sampled_step
    Pp = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [Pp, Pp, Pp, Pp, ctypes.c_double, Pp, Pp, Pp]
    p = Params(**DRAG)
    x, xc, par = initial_state(9), p.xc0(), p.controller_vector()
    ctl, paper = Controller(p, backend="casadi", sample_rate=100.0), Controller(Params(), backend="casadi",
                                                                              sample_rate=100.0)
    T, G = ctypes.c_double(), np.zeros(3)

    def ptr(a):
        return a.ctypes.data_as(Pp)
    for k in range(5):
        r = np.asarray(helix().function(k * 0.01)).ravel()
        code = fn(ptr(x), ptr(xc), ptr(r), ptr(par), 0.01, ctypes.byref(T), ptr(G), None)
        Tc, Gc = ctl.step(k * 0.01, x, r)
        T0, G0 = paper.step(k * 0.01, x, r)
        assert code == 0 and T.value == pytest.approx(Tc, rel=1e-12) and np.allclose(G, Gc, rtol=1e-12)
        assert np.allclose(xc, ctl.xc, rtol=1e-12, atol=1e-15)
        assert not np.allclose(G, G0, rtol=1e-6)
    assert not np.allclose(ctl.xc, paper.xc, rtol=1e-6)


def test_for_vehicle_drag_ned_sets_the_fields_and_refuses_bad_input():
    on = Params.for_vehicle(**VEHICLE, drag_ned=(0.75, 1.8))
    off = Params.for_vehicle(**VEHICLE)
    assert (on.drag_ned_xy, on.drag_ned_z, off.drag_ned_xy, off.drag_ned_z) == (0.75, 1.8, 0.0, 0.0)
    assert on.replace(drag_ned_xy=0.0, drag_ned_z=0.0).to_dict() == off.to_dict()
    assert "drag_ned_xy" in on.derivation and "drag_ned_xy" not in off.derivation
    for bad in ((0.75,), (0.75, 1.8, 1.0), (-0.1, 1.0), (0.75, float("nan")), "ab", 3.0):
        with pytest.raises(ParameterError) as e:
            Params.for_vehicle(**VEHICLE, drag_ned=bad)
        assert e.value.parameter == "drag_ned"
