"""Memory and CSV size per output row of `simulate` (the basis of simulate.MAX_ROWS and
BYTES_PER_ROW, README "Reliability").  Integrates 1 s of Section 5 at dt = 1/n (n rows)
in a fresh process per n and reports the growth of the peak RSS per row.

    python3 benchmarks/memory_per_row.py [n ...]      (default 100000 200000)
"""
import os
import resource
import subprocess
import sys
import tempfile

CHILD = """
import os, resource, sys
from tpv_sym import io
from tpv_sym.simulate import simulate
n = int(sys.argv[1])
r0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
r = simulate(t_final=1.0, dt=1.0 / n)
io.write_trajectory(r, sys.argv[2])
r1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(n, (r1 - r0) * 1024 / n, os.path.getsize(sys.argv[2]) / n)
"""


def main(sizes):
    print(f"{'rows':>8} {'peak RSS / row [KB]':>20} {'CSV / row [bytes]':>18}")
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            out = subprocess.run([sys.executable, "-c", CHILD, str(n), os.path.join(tmp, "t.csv")],
                                 capture_output=True, text=True, check=True).stdout.split()
            print(f"{int(out[0]):>8} {float(out[1]) / 1024:>20.2f} {float(out[2]):>18.0f}")


if __name__ == "__main__":
    assert resource  # the child measures; imported here so a missing module fails early
    main([int(a) for a in sys.argv[1:]] or [100000, 200000])
