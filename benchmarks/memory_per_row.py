"""Memory and CSV size per output row of `simulate` (the basis of simulate.MAX_ROWS and
BYTES_PER_ROW, tpv_sym/cli/README.md, "Reliability").  Integrates 1 s of Section 5 at dt = 1/n (n rows)
in a fresh process per n and reports the growth of the peak RSS per row.  Then the same
for a row of `montecarlo` (batch.MAX_RUNS): 10^4 rows held in memory (tracemalloc) and
written to runs.csv.

    python3 benchmarks/memory_per_row.py [n ...]      (default 100000 200000)
"""
import os
import resource
import subprocess
import sys
import tempfile

CHILD = """
import os, resource, sys
from tpv_sym import files as io
from tpv_sym.sim.run import simulate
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


def batch_rows(n=10000):
    import pathlib
    import tracemalloc
    from tpv_sym.studies import batch
    spec = batch.run_spec(batch.Study(n=1), 0)
    tracemalloc.start()
    rows = [batch._row({**spec, "index": i}, "failed", "F_saturation", 1.25 + i, None, 0.5 + i, 0.9, 0.8 + i,
                       1.9 + i, 0.3 + i) for i in range(n)]
    mem = tracemalloc.get_traced_memory()[0] / n
    tracemalloc.stop()
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp, "runs.csv")
        batch._write_runs(path, rows, batch.ROW_FIELDS)
        print(f"montecarlo row: {mem:.0f} bytes in memory, {path.stat().st_size / n:.0f} bytes of runs.csv")


if __name__ == "__main__":
    assert resource  # the child measures; imported here so a missing module fails early
    main([int(a) for a in sys.argv[1:]] or [100000, 200000])
    batch_rows()
