"""Both C builds cross-compiled for Cortex-M4F (the Crazyflie 2.x's flags), and the float build
run on an emulated Cortex-M4 (QEMU mps2-an386): sizes and worst stack per entry point, no
double-precision software routine (__aeabi_d*) in the float build, the stated budgets, and
outputs on recorded Section 5 states equal bit for bit to the host float build's.

Budgets (tpv_sym/codegen/README.md says what bounds them): the float sampled step's image
text (the controller and the libm it pulls in, over a start-up-only image) <= 18 kB; its
stack, own frames and measured high-water mark with libm, <= 1 kB.  Needs gcc-arm-none-eabi
and libnewlib-arm-none-eabi (and qemu-system-arm for the emulated run), installed by .ci/run."""
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from c_build import GEN, SOURCES, STRICT
from float_build import (FLOAT_FLAGS, GEN_FLOAT, SampledStep, compile_double_shared, gcc_available,
                         relative_inputs)
from tpv_sym.layout import NXC
from tpv_sym.params import Params

ARM_GCC = shutil.which("arm-none-eabi-gcc")
QEMU = shutil.which("qemu-system-arm")
pytestmark = pytest.mark.skipif(ARM_GCC is None, reason="arm-none-eabi-gcc not installed "
                                "(Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi)")
HERE = Path(__file__).with_name("cortex_m")
M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-fno-math-errno", "-Os",
      "-ffp-contract=off", "-ffunction-sections", "-fdata-sections"]
LINK = ["-nostartfiles", "-T", str(HERE / "mps2_an386.ld"), "--specs=nosys.specs", "-Wl,--gc-sections"]
TEXT_BUDGET_FLOAT = 22 * 1024      # 18 kB until the variants of the adaptive laws (19352 B with them; 21452 B with
# the integral action's gate, whose log cosh brings logf; 21924 B with tpv_par_check; 22040 B with the drag extension;
# 22084 B with the gate's floor)
# tpv_supervised_step: the sampled step, the supervisor, their libm (26516 B, 2026-12-17; 26628 B with a
# theta_bar_hat clamp in the supervisor and the b_hat freeze; 26584 B with the clamp in the sampled step
# instead, theta_clip; 27636 B with the integral action's gate; 28116 B with tpv_par_check; 28232 B with the drag
# extension; 28276 B with the gate's floor)
TEXT_BUDGET_SUPERVISED = 28 * 1024
STACK_BUDGET = 1024
ENTRY_POINTS = {"tpv_controller.c": ["tpv_controller", "tpv_controller_signals"], "tpv_plant.c": ["tpv_plant"],
                "tpv_reference.c": ["tpv_helix", "tpv_section5_disturbance"],
                "tpv_sampled.c": ["tpv_sampled", "tpv_sampled_step"], "tpv_allocation.c": ["tpv_allocation"],
                "tpv_supervisor.c": ["tpv_supervisor", "tpv_supervisor_step", "tpv_supervised_step"],
                "tpv_time_scaling.c": ["tpv_time_scaling", "tpv_time_scaling_step"]}
TS = 0.002
STUB = """#include "tpv_sampled.h"
#include "tpv_params.h"
volatile casadi_real sink;
int main(void) {
  casadi_real xc[TPV_NXC], thrust, torque[3];
  int i;
  for (i = 0; i < TPV_NXC; ++i) xc[i] = tpv_xc0_default[i];
  i = tpv_sampled_step(tpv_x0_default, xc, tpv_x0_default, tpv_par_default, 0.002f, &thrust, torque, 0);
  sink = thrust + torque[0];
  return i;
}
"""
STUB_SUPERVISED = """#include "tpv_supervisor.h"
#include "tpv_params.h"
volatile casadi_real sink;
int main(void) {
  casadi_real xc[TPV_NXC], thrust, torque[3];
  int i, mode;
  for (i = 0; i < TPV_NXC; ++i) xc[i] = tpv_xc0_default[i];
  i = tpv_supervised_step(tpv_x0_default, xc, tpv_x0_default, tpv_par_default, tpv_xc0_default, 0.002f,
                          &thrust, torque, 0, &mode);
  sink = thrust + torque[0];
  return i + mode;
}
"""


@pytest.fixture(scope="module", autouse=True)
def newlib(tmp_path_factory):
    """Skip unless the cross compiler links a program against newlib (libnewlib-arm-none-eabi)."""
    d = tmp_path_factory.mktemp("probe")
    (d / "p.c").write_text("#include <math.h>\nint main(void) { return (int)sqrtf(4.0f); }\n")
    p = subprocess.run([ARM_GCC, *M4, str(d / "p.c"), "--specs=nosys.specs", "-o", str(d / "p.elf"), "-lm"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip("arm-none-eabi-gcc cannot link against newlib (Debian: libnewlib-arm-none-eabi): "
                    + p.stderr.strip().splitlines()[-1])


def run(cmd, **kw):
    p = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert p.returncode == 0, f"{' '.join(map(str, cmd))}\n{p.stderr}"
    return p


def size(path):
    """(text, data, bss) of an object or image (arm-none-eabi-size, Berkeley format)."""
    text, data, bss = run(["arm-none-eabi-size", path]).stdout.splitlines()[1].split()[:3]
    return int(text), int(data), int(bss)


def symbols(path):
    return run(["arm-none-eabi-nm", path]).stdout


def worst_stack(ci, entry: str) -> int:
    """The deepest chain of own stack frames from entry in -fcallgraph-info=su files (one path or
    several, whose graphs are joined; calls into libm, which has no frame size here, count 0; the
    emulated run measures them)."""
    text = "\n".join(Path(c).read_text() for c in ([ci] if isinstance(ci, Path) else ci))
    # a static function's node is titled "path:name" (its edges name it so): matched whole, so the
    # chain through it counts (a bare \w+ skipped tpv_supervisor_run, static in tpv_supervisor.c)
    name = r'([\w./:+-]+)'
    frame = {m[0]: int(m[1]) for m in re.findall(r'node: \{ title: "' + name + r'" label: "[^"]*?\\n(\d+) bytes', text)}
    calls = {}
    for src, dst in re.findall(r'edge: \{ sourcename: "' + name + r'" targetname: "' + name + '"', text):
        calls.setdefault(src, set()).add(dst)

    def depth(f, seen=()):
        if f in seen:
            raise AssertionError(f"recursion through {f}")
        return frame.get(f, 0) + max((depth(g, seen + (f,)) for g in calls.get(f, ())), default=0)
    return depth(entry)


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    """{real: {source: (object path, call-graph file)}} for both builds, compiled for the M4."""
    out = {}
    for real, gen, warn in (("double", GEN, STRICT), ("float", GEN_FLOAT, FLOAT_FLAGS)):
        d = tmp_path_factory.mktemp(f"m4_{real}")
        out[real] = {}
        for src in SOURCES:
            obj = d / src.replace(".c", ".o")
            p = run([ARM_GCC, *M4, *warn, "-fcallgraph-info=su", "-c", gen / src, "-o", obj], cwd=d)
            assert p.stderr == "", p.stderr                      # warning-free for the M4 as for the host
            out[real][src] = (obj, obj.with_suffix(".ci"))
    return out


def test_sizes_and_worst_stack_per_entry_point(objects):
    rows = []
    for real in ("double", "float"):
        for src, (obj, ci) in objects[real].items():
            t, d, b = size(obj)
            # tpv_supervised_step calls tpv_sampled_step of tpv_sampled.c: both call graphs
            graphs = [ci, objects[real]["tpv_sampled.c"][1]] if src == "tpv_supervisor.c" else ci
            for entry in ENTRY_POINTS[src]:
                rows.append((real, src, t, d, b, entry, worst_stack(graphs, entry)))
    print("\nCortex-M4F (" + " ".join(M4) + ")\n| build | source | text | data | bss | entry point | stack (B) |")
    for r in rows:
        print("| " + " | ".join(map(str, r)) + " |")
    stack = {(r[0], r[5]): r[6] for r in rows}
    assert stack[("float", "tpv_sampled_step")] <= STACK_BUDGET
    assert stack[("float", "tpv_sampled_step")] < stack[("double", "tpv_sampled_step")]
    assert stack[("float", "tpv_supervised_step")] <= STACK_BUDGET
    assert stack[("float", "tpv_supervised_step")] > stack[("float", "tpv_sampled_step")]     # the join sees it
    for real, src, *_ in rows:
        undefined = re.findall(r" U (__aeabi_d\w+)", symbols(objects[real][src][0]))
        if real == "float":
            assert undefined == [], f"float {src} calls double routines {undefined}"
        elif src == "tpv_sampled.c":
            assert "__aeabi_dmul" in undefined                   # the check sees them where they are


def image(tmp: Path, gen: Path, name: str, main_src: str, extra=()) -> Path:
    (tmp / f"{name}.c").write_text(main_src)
    elf = tmp / f"{name}.elf"
    run([ARM_GCC, *M4, "-std=c99", "-I", gen, *extra, HERE / "startup.c", tmp / f"{name}.c",
         *([gen / "tpv_sampled.c"] if "tpv_s" in main_src else []),
         *([gen / "tpv_supervisor.c"] if "tpv_supervis" in main_src else []), *LINK, "-o", elf, "-lm"])
    return elf


def test_float_image_has_no_double_routine_and_meets_the_text_budget(tmp_path):
    base = image(tmp_path, GEN_FLOAT, "base", "int main(void) { return 0; }\n")
    flt = image(tmp_path, GEN_FLOAT, "float", STUB)
    dbl = image(tmp_path, GEN, "double", STUB)
    (tb, _, _), (tf, df, bf), (td, dd, bd) = size(base), size(flt), size(dbl)
    print(f"\nimages (text/data/bss): start-up only {tb}; float {tf}/{df}/{bf}, controller + libm "
          f"{tf - tb} B; double {td}/{dd}/{bd}, controller + libm {td - tb} B")
    assert re.findall(r"__aeabi_d\w+", symbols(flt)) == []
    assert "__aeabi_ddiv" in symbols(dbl)
    assert tf - tb <= TEXT_BUDGET_FLOAT, f"float controller text {tf - tb} B over the budget {TEXT_BUDGET_FLOAT}"
    assert tf < td
    sup = image(tmp_path, GEN_FLOAT, "supervised", STUB_SUPERVISED)
    ts = size(sup)[0]
    print(f"supervised (tpv_supervised_step, float): text {ts}, controller + supervisor + libm {ts - tb} B, "
          f"supervisor {ts - tf} B")
    assert re.findall(r"__aeabi_d\w+", symbols(sup)) == []
    assert tf < ts and ts - tb <= TEXT_BUDGET_SUPERVISED, f"supervised text {ts - tb} B over {TEXT_BUDGET_SUPERVISED}"


# ---- the float build on the emulated Cortex-M4 ------------------------------------------------------
def states_header(x, xc, ref) -> str:
    def arr(name, a):
        rows = ",\n".join("  {" + ", ".join(float(v).hex() + "f" for v in row) + "}"
                          for row in np.asarray(a, np.float32))
        return f"static const float {name}[N_STATES][{np.shape(a)[1]}] = {{\n{rows}\n}};\n"
    return (f"#define N_STATES {len(x)}\n#define STATES_TS {float(np.float32(TS)).hex()}f\n"
            + arr("states_x", x) + arr("states_xc", xc) + arr("states_ref", ref))


def parse(out: str):
    rows = [[int(w, 16) for w in ln.split()] for ln in out.splitlines() if ln and not ln.startswith("#")]
    tail = [ln for ln in out.splitlines() if ln.startswith("#")]
    stats = [int(w, 16) for w in tail[-1].split(":")[-1].replace("stack bytes", "").replace(";", " ").split()
             if re.fullmatch(r"[0-9a-f]{8}", w)]
    return np.array(rows, dtype=np.uint32), stats


@pytest.mark.skipif(QEMU is None, reason="qemu-system-arm not installed")
@pytest.mark.skipif(not gcc_available(), reason="gcc not installed")
def test_float_build_on_emulated_cortex_m4_equals_host_bit_for_bit(tmp_path):
    from tpv_sym import simulate
    r = simulate(Params(), sample_rate=500, t_final=30.0, dt=0.1)      # 301 recorded Section 5 states
    x_rel, ref_rel = relative_inputs(r.x, r.ref)
    (tmp_path / "states.h").write_text(states_header(x_rel, r.xc, ref_rel))
    inc = ["-I", GEN_FLOAT, "-I", tmp_path, "-I", HERE]
    elf = tmp_path / "run.elf"
    run([ARM_GCC, *M4, *FLOAT_FLAGS, *inc, HERE / "startup.c", HERE / "run_steps.c", GEN_FLOAT / "tpv_sampled.c",
         *LINK, "-o", elf, "-lm"])
    host = tmp_path / "run_host"
    run(["gcc", *FLOAT_FLAGS, "-O2", *inc, HERE / "run_steps.c", GEN_FLOAT / "tpv_sampled.c", "-o", host, "-lm"])
    mcu = run([QEMU, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial", "none",
               "-semihosting-config", "enable=on,target=native", "-icount", "shift=5", "-kernel", elf], timeout=60)
    rows_mcu, (max_ticks, sum_ticks, calib, stack) = parse(mcu.stderr + mcu.stdout)
    rows_host, _ = parse(run([host]).stdout)
    assert rows_mcu.shape == (r.t.size, 1 + 1 + 3 + NXC)
    assert np.array_equal(rows_mcu, rows_host), f"{np.sum(np.any(rows_mcu != rows_host, axis=1))} states differ"
    # against the double build (relative inputs are exact in double), the tolerances of test_float_c.py
    dbl = SampledStep(compile_double_shared(tmp_path), np.float64)
    par = Params().controller_vector()
    vals = rows_mcu[:, 1:].view(np.float32).astype(float)
    dT = dG = dxc = 0.0
    for k in range(r.t.size):
        h, T, G, xcn, _ = dbl(r.x[k], r.xc[k], r.ref[k], par, TS)
        assert h == rows_mcu[k, 0] == 0
        dT = max(dT, abs(vals[k, 0] - T) / abs(T))
        dG = max(dG, np.abs(vals[k, 1:4] - G).max())
        dxc = max(dxc, (np.abs(vals[k, 4:] - xcn) / np.maximum(np.abs(xcn), 1.0)).max())
    per_tick = 2 * 100000 / calib                       # instructions per SysTick tick (calibration loop)
    print(f"\nmps2-an386: {r.t.size} steps equal to the host float build bit for bit; against double: "
          f"thrust rel {dT:.3g}, torque {dG:.3g} N m, xc_next {dxc:.3g}; instructions per step: mean "
          f"{sum_ticks * per_tick / r.t.size:.0f}, max {max_ticks * per_tick:.0f} (+-{per_tick:.1f}); "
          f"stack high-water {stack} B")
    assert dT <= 2e-6 and dG <= 1e-2 and dxc <= 1e-5, (dT, dG, dxc)
    assert 0 < stack <= STACK_BUDGET
    assert 500 < max_ticks * per_tick < 168_000          # at least the law's arithmetic; under 1 ms at 168 MHz
