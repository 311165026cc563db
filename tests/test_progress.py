"""tpv_sym.progress: a tqdm bar on a terminal, plain lines elsewhere, nothing when quiet."""
import io

from tpv_sym import progress


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_plain_lines_when_not_a_terminal():
    s = io.StringIO()
    with progress.bar(4, "montecarlo", stream=s, delay=0, interval=0) as b:
        for _ in range(4):
            b.update(1)
            b.set_postfix_str("converged 1")
    out = s.getvalue()
    assert "\r" not in out
    lines = out.splitlines()
    assert len(lines) == 5                       # one per update (interval 0) and a last one
    assert lines[0].startswith("montecarlo: 1/4 run (25%)") and "ETA" in lines[0]
    assert lines[-1].startswith("montecarlo: 4/4 run (100%)") and lines[-1].endswith("converged 1")


def test_plain_lines_are_periodic():
    s = io.StringIO()
    with progress.bar(1000, "verify", unit="entry", stream=s, delay=0, interval=3600) as b:
        for _ in range(1000):
            b.update(1)
    assert len(s.getvalue().splitlines()) == 2    # the first update, then the final line


def test_short_tasks_print_nothing():
    s = io.StringIO()
    with progress.bar(3, "simulate", unit="s", stream=s) as b:   # default delay 2 s
        b.update(3)
    assert s.getvalue() == ""


def test_float_totals():
    s = io.StringIO()
    with progress.bar(100.0, "simulate", unit="s", stream=s, delay=0, interval=0) as b:
        b.update(0.25)
    assert s.getvalue().splitlines()[0].startswith("simulate: 0.25/100 s (0%)")
    t = _Tty()
    with progress.bar(100.0, "simulate", unit="s", stream=t, delay=0) as b:
        b.update(0.25)
    assert "0.25/100 s" in t.getvalue()


def test_terminal_gets_a_tqdm_bar():
    t = _Tty()
    with progress.bar(4, "montecarlo", stream=t, delay=0) as b:
        b.update(4)
    out = t.getvalue()
    assert "\r" in out and "4/4" in out and "100%" in out


def test_quiet_prints_nothing():
    for s in (io.StringIO(), _Tty()):
        with progress.bar(4, "montecarlo", quiet=True, stream=s, delay=0, interval=0) as b:
            b.update(4)
            b.set_postfix_str("x")
        assert s.getvalue() == ""


def test_verify_progress_has_a_total_and_an_eta(monkeypatch, capsys, tmp_path):
    """`tpv-sym verify` (~2 min with --method both) ticks against the number of entries a
    checking-free pass counts, so its progress says n/total and an ETA; --quiet shows none.
    One group (kinematics, 4 entries) and 3 samples keep it cheap."""
    from tpv_sym.cli import app as cli
    from tpv_sym import verify
    from tpv_sym.verify.core import Context
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    monkeypatch.chdir(tmp_path)
    assert verify.count(Context(None), "sample") == len(verify.run(samples=3))   # the count is the real one
    monkeypatch.setattr(verify, "GROUPS", (verify.kinematics,))
    assert cli.main(["verify", "--samples", "3", "--out", ""]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err[0].startswith("verify: 1/4 entry (25%)") and "ETA" in err[0], err
    assert err[-1].startswith("verify: 4/4 entry (100%)"), err
    assert cli.main(["verify", "--samples", "3", "--out", "", "--quiet"]) == 0
    assert "verify:" not in capsys.readouterr().err


def test_progress_during_the_one_c_call_of_the_native_and_sampled_drivers(monkeypatch, capsys):
    """The native driver (and the sampled one) integrate the horizon in one C call; a thread
    reads the row count the driver keeps up to date, so the bar moves during the call (not
    only its last line at the end)."""
    from tpv_sym.sim import native
    from tpv_sym.sim.run import simulate
    if not native.available():
        import pytest
        pytest.skip(f"native path not available here: {native.unavailable_reason()}")
    monkeypatch.setattr(progress, "DELAY", 0.0)
    monkeypatch.setattr(progress, "INTERVAL", 0.0)
    monkeypatch.setattr(progress, "POLL", 0.02)
    for kw in ({"t_final": 100.0}, {"t_final": 300.0, "dt": 0.1, "sample_rate": 1000.0}):
        r = simulate(progress=True, **kw)
        lines = capsys.readouterr().err.splitlines()
        done = [float(line.split(":")[1].split("/")[0]) for line in lines]
        total = kw["t_final"]
        assert any(0 < d < total for d in done), (kw, lines)       # lines while the call ran
        assert done == sorted(done) and abs(done[-1] - r.t[-1]) < 1e-3 * total   # monotone, to the last row
