"""Helpers to compile the committed generated/ C sources for the tests."""
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GEN = ROOT / "generated"
SOURCES = ["tpv_controller.c", "tpv_plant.c", "tpv_reference.c", "tpv_sampled.c", "tpv_allocation.c",
           "tpv_supervisor.c", "tpv_time_scaling.c"]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]


def compile_shared(out_dir: Path, opt="-O2") -> Path:
    lib = out_dir / "libtpv.so"
    subprocess.run(["gcc", *STRICT, opt, "-fPIC", "-shared", "-o", str(lib),
                    *[str(GEN / s) for s in SOURCES], "-lm"], check=True, capture_output=True, text=True)
    return lib
