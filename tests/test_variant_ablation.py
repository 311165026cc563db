"""examples/variant_ablation.py without flying: its departures are for_vehicle's switches and
variant fields, its flights, its table, and its bad options (one line, exit status 2)."""
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

from tpv_sym.params import vehicles
from tpv_sym.params.variants import VARIANTS

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))
import variant_ablation as va  # noqa: E402


def test_every_departure_is_a_for_vehicle_switch_or_variant_fields_and_names_what_it_turns_off():
    keywords = inspect.signature(vehicles.derive).parameters
    for name, (switches, fields, what) in va.ABLATIONS.items():
        assert bool(switches) != bool(fields), name               # one mechanism each
        assert all(k in keywords for k in switches), name
        assert all(f in VARIANTS and v == 0 for f, v in fields.items()), name     # 0: the paper's term
        assert what
    assert set(va.NAMES) == set(va.BASES) | set(va.ABLATIONS) and len(va.NAMES) == len(set(va.NAMES))
    assert va.variant("full") is None and va.variant("paper") is None
    assert va.variant("integral_action") == ({"integral_action": False}, {})


def test_flights_are_seed_by_seed_with_every_name():
    todo = va.flights(["rotorpy"], ["noise", "wind"], ["hummingbird"], [2, 1], ["full", "paper", "theta_clip"])
    assert len(todo) == len(set(todo)) == 2 * 2 * 3
    assert [j[3] for j in todo] == [2] * 6 + [1] * 6
    assert todo[0] == ("rotorpy", "hummingbird", "noise", 2, "full")


def test_table_marks_the_same_parameters_and_counts_better_and_worse():
    def row(v, seed, name, err, status="ok"):
        return {"sim": "rotorpy", "vehicle": v, "case": "noise", "seed": seed, "controller": name, "status": status,
                "rms_error_late": err}
    rows = [row("crazyflie", 1, "full", 0.010), row("crazyflie", 1, "paper", 0.005),
            row("crazyflie", 1, "integral_action", 0.006), row("crazyflie", 1, "theta_clip", 0.02, "fly-away")]
    aliases = {("rotorpy", "crazyflie", "noise"): {"full": "full", "paper": "paper", "integral_action":
                                                   "integral_action", "theta_clip": "theta_clip", "yaw_rule": "full"}}
    rows += [row("crazyflie", 2, "full", 0.004), row("crazyflie", 2, "theta_clip", 0.004)]
    text = va.markdown(rows, ["full", "paper", "integral_action", "theta_clip", "yaw_rule"], aliases)
    assert "| noise | crazyflie | 1,2 | 10 / 4 | 5 / · | 6 / · | fly-away / 4 | = full |" in text
    assert "| − integral_action | 1 / 0 / 0, 0.6 |" in text and "| − yaw_rule | 0 / 2 / 0, 1 |" in text
    assert "| − theta_clip | 0 / 1 / 1, ∞ |" in text             # not ok where full flew: counted as worse


@pytest.mark.parametrize("args, says", [
    (["--variants", "integral_action,nope"], "--variants: nope not among integral_action"),
    (["--variants", "theta_clip,theta_clip"], "--variants: 'theta_clip,theta_clip' names one twice"),
    (["--cases", ""], "--cases: empty not among"),
    (["--vehicles", ""], "--vehicles: empty not among"),            # not 'every vehicle'
    (["--table", "--out", "/nonexistent/ablation"], "--table: '/nonexistent/ablation/variant_ablation.jsonl' holds no flight"),
    (["--seeds", "1,x"], "--seeds: '1,x' is not a comma-separated list of integers"),
    (["--workers", "0"], "--workers: 0 is out of range"),
    (["--t-final", "nan"], "--t-final: nan is out of range"),
    (["--colour"], "unrecognized arguments: --colour"),
])
def test_bad_options_are_one_line_and_exit_2(args, says):
    r = subprocess.run([sys.executable, str(ROOT / "examples" / "variant_ablation.py"), *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("variant_ablation: ") and says in lines[0], r.stderr


def test_a_departure_that_changes_no_parameter_is_not_flown_but_named_after_the_flight_it_equals():
    pytest.importorskip("rotorpy")
    names = list(va.NAMES)
    noise = va.same_as("rotorpy", "hummingbird", "noise", names)
    # the Hummingbird's omega_att is set by its sample rate, so the lag margin and the pole rule that judges
    # it change nothing; its yaw rule acts under noise (the Crazyflie's yaw noise torque is within budget)
    assert noise["lag_margin"] == noise["pole_lag_margin"] == "full"
    assert all(noise[n] == n for n in ("paper", "integral_action", "integral_gate", "kappa_leaks", "estimate_bounds",
                                       "theta_clip", "dead_zones", "mu1_dead_zone", "drag", "yaw_rule"))
    assert va.same_as("rotorpy", "crazyflie", "noise", names)["yaw_rule"] == "full"
    still = va.same_as("rotorpy", "crazyflie", "wind", names)          # no noise: no dead-zones, no noise rules
    assert still["dead_zones"] == still["pole_lag_margin"] == still["yaw_rule"] == "full"
    assert still["lag_margin"] == "lag_margin"
    off = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym", va.variant("integral_action"))
    assert off.lambda_b == 0 and off.kappa1_leak > 0 and off.theta_clip == 1      # only that one off
    full = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym")
    ungated = va.ff.controller_params("rotorpy", "crazyflie", "wind", "tpv_sym", va.variant("integral_gate"))
    assert full.b_hat_gate > 0 and ungated.b_hat_gate == 0                          # the ungated rule ...
    assert ungated.lambda_b == pytest.approx(full.lambda_b * vehicles.B_RATE_DIVISOR_GATED / vehicles.B_RATE_DIVISOR)


def _changed(a, b) -> set:
    """The Params fields in which ``a`` and ``b`` differ (not the derivation's text)."""
    return {k for k, v in a.to_dict().items() if v != b.to_dict()[k]}


def test_each_field_ablation_changes_only_its_fields_and_each_switch_only_what_its_rule_derives():
    pytest.importorskip("rotorpy")
    for case in ("noise", "heavy"):
        full = va.params_of("rotorpy", "crazyfliebrushless", case, "full")
        for name, (switches, fields, _) in va.ABLATIONS.items():
            if fields:
                assert _changed(full, va.params_of("rotorpy", "crazyfliebrushless", case, name)) <= set(fields), name
    full = va.params_of("rotorpy", "crazyfliebrushless", "noise", "full")
    kept = va.params_of("rotorpy", "crazyfliebrushless", "noise", "mu1_dead_zone")
    assert _changed(full, kept) == {"s2_dead_zone"}                  # the dead-zone of (37), kept
    assert full.s2_dead_zone == 0 < kept.s2_dead_zone and kept.mu1_hat_bound > 0       # mu1_hat still projected


def test_the_drag_ablation_is_rotorpys_vehicle_params_without_drag_and_the_paper_row_has_no_drag():
    pytest.importorskip("rotorpy")
    import importlib

    from tpv_sym.integrations.rotorpy import vehicle_params
    for v in ("crazyflie", "crazyfliebrushless", "hummingbird"):
        qp = importlib.import_module(f"rotorpy.vehicles.{v}_params").quad_params
        full, off = (va.params_of("rotorpy", v, "heavy", n) for n in ("full", "drag"))
        assert _changed(full, off) == {"drag_ned_xy", "drag_ned_z"} and full.drag_ned_xy > 0 and full.drag_ned_z > 0
        assert off == vehicle_params(qp, va.ff.RATES["rotorpy"], drag=False)           # the user's switch
        paper = va.params_of("rotorpy", v, "heavy", "paper")
        assert paper.drag_ned_xy == paper.drag_ned_z == 0                 # the paper's law has no drag extension
        assert paper == va.ff.controller_params("rotorpy", v, "heavy", "paper") == va.ff._paper_law(off)
    # the PX4 SIH file has no rotor drag: nothing to turn off, not flown
    assert va.same_as("rotorpy", "px4_sihsim_quadx", "heavy", list(va.NAMES))["drag"] == "full"
    assert va.same_as("rotorpy", "hummingbird", "heavy", list(va.NAMES))["drag"] == "drag"


def test_mu1_dead_zone_is_switched_only_under_noise_elsewhere_the_flight_is_full():
    pytest.importorskip("rotorpy")
    assert va.variant("mu1_dead_zone", "noise") == ({"mu1_dead_zone": True}, {})
    assert va.variant("mu1_dead_zone", "wind") == ({}, {})           # for_vehicle refuses the switch without noise=
    for case in ("wind", "heavy"):
        assert va.same_as("rotorpy", "crazyflie", case, list(va.NAMES))["mu1_dead_zone"] == "full"
    assert va.same_as("rotorpy", "crazyflie", "noise", list(va.NAMES))["mu1_dead_zone"] == "mu1_dead_zone"


def test_on_crazyflow_the_drag_ablation_is_full_and_mu1_dead_zone_flies_under_noise():
    pytest.importorskip("crazyflow")
    drone = va.ff.CRAZYFLOW_DRONES[0]
    noise = va.same_as("crazyflow", drone, "noise", list(va.NAMES))
    assert noise["drag"] == "full" and noise["mu1_dead_zone"] == "mu1_dead_zone"     # crazyflow's Params: no drag
    full, kept = (va.params_of("crazyflow", drone, "noise", n) for n in ("full", "mu1_dead_zone"))
    assert _changed(full, kept) == {"s2_dead_zone"}
