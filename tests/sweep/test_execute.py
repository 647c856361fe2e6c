"""Running sweeps through a real Dask LocalCluster on loopback: outputs, resume,
failures, --retry-failed, and kill-and-resume of a sweep running in a subprocess."""

import csv
import json
import logging
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest

from deafem.cli import main
from deafem.sweep import run_sweep
from deafem.sweep.values import parse_grid_option

TINY = {
    "kind": "homogeneous",
    "name": "tiny",
    "block": {"elements": [1, 1, 1]},
    "loading": {"field": {"to": "10 kV/mm", "steps": 2}},
    "solver": {"element": "hex8"},
    "output": {"vtu": False, "plots": False},
}

TINY_TOML = """
kind = "homogeneous"
name = "tiny"
[block]
elements = [1, 1, 1]
[loading]
field = { to = "10 kV/mm", steps = 2 }
[solver]
element = "hex8"
[output]
vtu = false
plots = false
"""


@pytest.fixture(scope="module")
def scheduler():
    """Address of a LocalCluster (2 single-threaded worker processes, loopback) shared by the module."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        scheduler_kwargs={"dashboard_address": ":0"},
        silence_logs=logging.ERROR,
    ) as cluster:
        yield cluster.scheduler_address


def read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def events(out: Path, kind: str) -> Counter:
    """How often each point hash has an attempts.jsonl event of ``kind``."""
    if not (out / "attempts.jsonl").exists():
        return Counter()
    lines = [json.loads(line) for line in (out / "attempts.jsonl").read_text().splitlines()]
    return Counter(e["hash"] for e in lines if e["event"] == kind)


def complete(out: Path) -> dict[str, tuple[int, int]]:
    """Complete point folders -> (mtime_ns, inode) of their summary.json."""
    pts = out / "points"
    if not pts.is_dir():
        return {}
    res = {}
    for d in pts.iterdir():
        s = d / "summary.json"
        if not d.name.endswith(".partial"):
            try:
                st = s.stat()
            except FileNotFoundError:
                continue
            res[d.name] = (st.st_mtime_ns, st.st_ino)
    return res


def test_two_dimensional_sweep_outputs_and_rerun(tmp_path, scheduler):
    out = tmp_path / "sw"
    grid = {"loading.field.to": ["8 kV/mm", "10 kV/mm"], "solver.max_steps": [1, 400]}
    res = run_sweep(TINY, grid, out=out, scheduler=scheduler, progress=False, plot_interval=0.0)
    assert res.counts == {"ok": 2, "incomplete": 2, "failed": 0, "pending": 0}
    assert res.computed == 4 and res.reused == 0

    rows = read_csv(out / "sweep.csv")
    assert len(rows) == 4
    cols = list(rows[0])
    assert cols[:6] == ["point", "hash", "loading.field.to_V_per_m", "solver.max_steps", "status", "reason"]
    assert [float(r["loading.field.to_V_per_m"]) for r in rows] == [8e6, 8e6, 1e7, 1e7]
    assert [r["status"] for r in rows] == ["incomplete", "ok", "incomplete", "ok"]
    assert rows[0]["reason"].startswith("maximum number of steps (1) reached")
    assert rows[1]["reason"] == "target reached (field 8 MV/m)"
    # headline results: numeric scalars, nested tables flattened with their units in the names
    for c in (
        "closed_form_limit_point.field_V_per_m",
        "timing.newton_iterations",
        "dofs",
        "meta.wall_time_s",
        "max_field_error_rel_along_path",
    ):
        assert c in cols
    assert float(rows[1]["closed_form_limit_point.field_V_per_m"]) == pytest.approx(22.33e6, rel=1e-3)
    assert float(rows[1]["max_field_error_rel_along_path"]) < 1e-8
    assert not any(c.startswith("meta.versions") or c == "stop_reason" for c in cols)

    man = json.loads((out / "sweep.json").read_text())
    assert man["finished"] and man["shape"] == [2, 2] and man["counts"]["ok"] == 2
    assert man["grid"] == grid and man["columns"]["loading.field.to"] == "loading.field.to_V_per_m"
    for p, r in zip(man["points"], rows):
        assert p["hash"] == r["hash"] and p["status"] == r["status"] and p["folder"] == f"points/{p['hash']}"
        summary = json.loads((out / p["folder"] / "summary.json").read_text())
        assert summary["meta"]["config_sha256"] == p["config_sha256"]
        assert summary["meta"]["study"] == f"tiny-{p['hash']}"
    assert (out / "plots" / "summary.png").stat().st_size > 10_000  # heatmaps of the 2-D grid
    assert sorted(d.name for d in (out / "points").iterdir()) == sorted(r["hash"] for r in rows)
    assert not list((out / "failed").iterdir())

    # re-run: every point is complete, nothing is recomputed (incomplete ones included)
    before = complete(out)
    res2 = run_sweep(TINY, grid, out=out, scheduler=scheduler, progress=False, plots=False)
    assert res2.computed == 0 and res2.reused == 4 and res2.counts == res.counts
    assert complete(out) == before
    assert set(events(out, "start").values()) == {1}


def test_failed_point_is_recorded_and_retried_alone(tmp_path, scheduler):
    # far past pull-in, a load-controlled step fails at once: the run computes nothing
    base = {**TINY, "solver": {"element": "hex8", "method": "load", "min_step": 0.2, "max_step": 0.25}}
    grid = {"loading.field.to": ["10 kV/mm", "900 kV/mm"]}
    out = tmp_path / "sw"
    res = run_sweep(base, grid, out=out, scheduler=scheduler, progress=False, plot_interval=0.0)
    assert res.counts["ok"] == 1 and res.counts["failed"] == 1
    rows = read_csv(out / "sweep.csv")
    ok, bad = rows
    assert ok["status"] == "ok" and bad["status"] == "failed"
    assert bad["reason"].startswith("NothingComputed: ") and "no converged state past the start" in bad["reason"]
    assert bad["closed_form_limit_point.field_V_per_m"] == ""  # no results for a failed point
    rec = json.loads((out / "failed" / f"{bad['hash']}.json").read_text())
    assert rec["reason"] == bad["reason"] and rec["params"] == {"loading.field.to": "900 kV/mm"}
    assert "Traceback" in rec["traceback"] and rec["folder"] == f"failed/{bad['hash']}"
    assert (out / "failed" / bad["hash"] / "error.txt").exists()  # the partial run, kept aside
    assert not (out / "points" / bad["hash"]).exists() and not list((out / "points").glob("*.partial"))
    assert (out / "plots" / "summary.png").exists()  # line plots of the 1-D grid

    # a plain re-run keeps the failure; --retry-failed recomputes only the failed point
    res = run_sweep(base, grid, out=out, scheduler=scheduler, progress=False, plots=False)
    assert res.computed == 0 and res.counts["failed"] == 1
    assert events(out, "start") == Counter({ok["hash"]: 1, bad["hash"]: 1})
    res = run_sweep(base, grid, out=out, scheduler=scheduler, progress=False, plots=False, retry_failed=True)
    assert res.computed == 1 and res.counts["failed"] == 1
    assert events(out, "start") == Counter({ok["hash"]: 1, bad["hash"]: 2})
    assert events(out, "error") == Counter({bad["hash"]: 2})


def _kill_midway(cmd: list[str], out: Path, n_complete: int, log: Path) -> subprocess.Popen:
    """Start ``deafem sweep`` in its own session, SIGKILL it once ``n_complete`` points are complete."""
    with log.open("w") as fh:
        proc = subprocess.Popen(
            [sys.executable, "-m", "deafem.cli", "sweep", *cmd, "--out", str(out), "-q", "--no-plots"],
            start_new_session=True,
            stdout=fh,
            stderr=fh,
        )
    deadline = time.monotonic() + 90
    while len(complete(out)) < n_complete:
        if proc.poll() is not None:
            pytest.fail(f"the sweep ended (status {proc.returncode}) before it could be killed:\n{log.read_text()}")
        if time.monotonic() > deadline:
            os.killpg(proc.pid, signal.SIGKILL)
            pytest.fail(f"no {n_complete} points complete within 90 s:\n{log.read_text()}")
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    return proc


def _live_members(pgid: int) -> list[int]:
    """Processes of group ``pgid`` that are not zombies."""
    live = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                live.append(int(d.name))
    return live


def _check_resumed(out: Path, res, before: dict, n: int) -> None:
    assert res.counts == {"ok": n, "incomplete": 0, "failed": 0, "pending": 0}
    after = complete(out)
    assert len(after) == n
    assert {h: after[h] for h in before} == before  # complete points untouched
    starts, done = events(out, "start"), events(out, "done")
    assert all(starts[h] == 1 for h in before)  # ... and never started again
    assert set(starts) == set(after) and max(done.values()) == 1  # every point completed exactly once
    assert not list(out.rglob("*.partial")) and not list(out.glob("*.tmp"))
    rows = read_csv(out / "sweep.csv")
    assert len(rows) == n and {r["status"] for r in rows} == {"ok"}


def test_kill_and_resume_local_cluster(tmp_path, scheduler):
    """SIGKILL a sweep running on its own LocalCluster; its workers die with it; resuming
    computes exactly the points that were not complete."""
    study = tmp_path / "tiny.toml"
    study.write_text(TINY_TOML)
    out, option = tmp_path / "sw", "loading.field.to=5..12 kV/mm"
    proc = _kill_midway([str(study), "--grid", option, "--workers", "2"], out, 2, tmp_path / "log.txt")
    deadline = time.monotonic() + 20
    while _live_members(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _live_members(proc.pid), "worker processes outlived the killed sweep"
    before = complete(out)
    assert 2 <= len(before) < 8
    rows = read_csv(out / "sweep.csv")  # the partial table is readable
    assert len(rows) == 8 and {r["status"] for r in rows} <= {"ok", "pending"}

    key, values = parse_grid_option(option)
    res = run_sweep(study, {key: values}, out=out, scheduler=scheduler, progress=False, plots=False)
    assert res.reused == len(before) and res.computed == 8 - len(before)
    _check_resumed(out, res, before, 8)


def test_kill_and_resume_with_orphaned_remote_tasks(tmp_path, scheduler):
    """SIGKILL the client of a remote cluster: the workers finish the points they were
    running while the resumed sweep starts; the point locks make every point run once."""
    study = tmp_path / "tiny.toml"
    study.write_text(TINY_TOML)
    out, option = tmp_path / "sw", "loading.field.to=5..10 kV/mm"
    _kill_midway([str(study), "--grid", option, "--scheduler", scheduler], out, 2, tmp_path / "log.txt")
    before = complete(out)
    assert 2 <= len(before) < 6
    key, values = parse_grid_option(option)
    res = run_sweep(study, {key: values}, out=out, scheduler=scheduler, progress=False, plots=False)
    _check_resumed(out, res, before, 6)
    assert set(events(out, "start").values()) == {1}  # no point was started twice


def test_cli_sweep_on_default_local_cluster(tmp_path, capsys):
    study = tmp_path / "tiny.toml"
    study.write_text(TINY_TOML + '\n[sweep]\ngrid = { "loading.field.to" = "6,8 kV/mm" }\n')
    out = tmp_path / "sw"
    assert main(["sweep", str(study), "--out", str(out), "--workers", "1", "-q", "--no-plots"]) == 0
    assert "sweep complete" in capsys.readouterr().out
    man = json.loads((out / "sweep.json").read_text())
    assert man["scheduler"] == "LocalCluster(1 worker processes)" and man["counts"]["ok"] == 2
    assert main(["sweep", str(study), "--out", str(out), "--workers", "2", "--scheduler", "tcp://x:1"]) == 2
    assert "--workers sizes the local cluster" in capsys.readouterr().err
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert main(["sweep", str(study), "--out", str(other), "-q"]) == 2
    assert "is not a sweep folder (it holds notes.txt)" in capsys.readouterr().err
    assert sorted(e.name for e in other.iterdir()) == ["notes.txt"]


def test_ctrl_c_keeps_finished_points_and_says_how_to_resume(tmp_path):
    """SIGINT once the sweep is observably under way (running, two points committed, more
    to go): it exits with 130, says how to resume, and its manifest matches the disk.

    No sleep decides when to signal: the test waits (polling, without a tight deadline) for
    that state and fails with the sweep's stderr if the process ends first; the grid (48
    points, 2 workers) is far longer than the wait for two points."""
    study = tmp_path / "tiny.toml"
    study.write_text(TINY_TOML)
    out = tmp_path / "sw"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "deafem.cli",
            "sweep",
            str(study),
            "--grid",
            "loading.field.to=1..12 kV/mm",
            "--grid",
            "loading.field.steps=2..5",
            "--out",
            str(out),
            "--workers",
            "2",
            "-q",
            "--no-plots",
        ],
        start_new_session=True,
        # a child inherits an ignored SIGINT (SIG_IGN survives exec): when an earlier test in the
        # same worker left SIGINT ignored, the sweep never saw the signal and finished with 0;
        # a user's Ctrl-C reaches a process with the default disposition
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 600
    try:
        while len(complete(out)) < 2:
            if proc.poll() is not None:
                pytest.fail(
                    f"the sweep ended (status {proc.returncode}) before two points were complete:\n{proc.stderr.read()}"
                )
            if time.monotonic() > deadline:
                pytest.fail("no two points complete within 600 s")
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep finished before it could be interrupted"
        assert len(complete(out)) < 48
        os.kill(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130 and "run the same command again to resume" in err, err
    man = json.loads((out / "sweep.json").read_text())
    assert not man["finished"]
    done = complete(out)
    assert 2 <= len(done) < 48 and man["counts"]["ok"] == len(done)  # the manifest matches the disk
    assert {p["hash"] for p in man["points"] if p["status"] == "ok"} == set(done)


def test_stale_partial_folders_are_removed_and_recomputed(tmp_path, scheduler):
    from deafem.sweep import plan_sweep

    grid = {"loading.field.to": ["6 kV/mm"]}
    h = plan_sweep(TINY, grid).points[0].hash
    out = tmp_path / "sw"  # killed before its first sweep.json was written
    for name in (f"{h}.partial", "0123456789ab.partial"):
        (out / "points" / name).mkdir(parents=True)
        (out / "points" / name / "data.csv").write_text("half a row")
    (out / "locks").mkdir()
    res = run_sweep(TINY, grid, out=out, scheduler=scheduler, progress=False, plots=False)
    assert res.computed == 1 and res.counts["ok"] == 1
    assert sorted(d.name for d in (out / "points").iterdir()) == [h]
    assert "half a row" not in (out / "points" / h / "data.csv").read_text()
