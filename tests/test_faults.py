"""Fault injection: every file-system and cluster fault ends in one line, leaves no temporary file, keeps the old file.

The faults: a file that is not a regular file (a named pipe, the null device), a read-only folder (a read-only
file system where this machine allows mounting one, else a folder without write permission), a small file system
that fills up (a 64 KiB tmpfs, where the machine allows it), a writer that fails at byte N, a name too long, a folder
given as a file, ``kill -9`` at seeded random points of ``simulate --out`` and ``sweep`` (then the same command
again), corrupted or foreign chunks in a sweep's ``OUT.partial/`` and a second study on it, and schedulers that are
malformed, refused, or not Dask at all. Dask workers killed during a sweep, and Ctrl-C on one, are in the slow
tests at the end.
"""

from __future__ import annotations

import contextlib
import errno
import os
import random
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from teleop_analysis.cli import main
from teleop_analysis.engines import Engine, LocalEngine
from teleop_analysis.files import OutputError, atomic_path, check_output_path, read_input, write_bytes, write_text

LINEAR = ['simulation.level="linear"', 'simulation.method="expo-graded"', "simulation.horizon=2.0",
          "simulation.step=0.05", "operator.times=[0]", "operator.x=[0]", "operator.y=[0]"]
SETS = [a for s in LINEAR for a in ("--set", s)]
ROOT = os.geteuid() == 0
CLI = [sys.executable, "-c", "import sys; from teleop_analysis.cli import main; sys.exit(main(sys.argv[1:]))"]


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in Path(folder).rglob(".*tmp*"))


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, f"not one line:\n{err}"
    return lines[0]


@contextlib.contextmanager
def _mounted(path: Path, options: str):
    """A tmpfs at `path` (root only); skip where the machine does not allow mounting."""
    path.mkdir(parents=True, exist_ok=True)
    if not ROOT:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"this machine does not allow mounting a tmpfs: {done.stderr.decode(errors='replace')}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], capture_output=True)


@pytest.fixture
def read_only(tmp_path):
    """A read-only folder holding one old file ``old.txt``: a read-only tmpfs as root, else no write permission."""
    folder = tmp_path / "ro"
    if ROOT:
        with _mounted(folder, "size=64k,mode=0755"):
            (folder / "old.txt").write_text("old")
            subprocess.run(["mount", "-o", "remount,ro", str(folder)], check=True)
            yield folder
    else:
        folder.mkdir()
        (folder / "old.txt").write_text("old")
        folder.chmod(0o555)
        yield folder
        folder.chmod(0o755)


@pytest.fixture
def small_fs(tmp_path):
    """A 64 KiB tmpfs (root only) holding one old file ``old.txt``."""
    with _mounted(tmp_path / "small", "size=64k") as folder:
        (folder / "old.txt").write_text("old")
        yield folder


# --- the one atomic writer ------------------------------------------------------------------------------------


def test_a_named_pipe_is_refused_never_replaced_nor_written_through(tmp_path):
    fifo = tmp_path / "out.txt"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match=r"out\.txt is a named pipe, not a regular file: only a regular file"):
        write_text(fifo, "data")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and _temporaries(tmp_path) == []


@pytest.mark.skipif(not ROOT, reason="making a character device needs root")
def test_a_character_device_is_refused_and_left_a_device(tmp_path, capsys):
    dev = tmp_path / "null"
    os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 3))  # the null device's numbers, in a test folder
    with pytest.raises(OutputError, match="is a character device, not a regular file"):
        write_bytes(dev, b"x")
    for argv in (["simulate", *SETS, "--out", str(dev)], ["sweep", *SETS, "--grid", "defaults.gain=5:6:2",
                                                         "--metric", "final-sync-error", "--out", str(dev) + ".nc"]):
        if argv[0] == "sweep":
            os.mknod(str(dev) + ".nc", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        assert main(argv) == 2
        assert "is a character device, not a regular file" in _one_line(capsys.readouterr().err)
    assert stat.S_ISCHR(os.lstat(dev).st_mode) and stat.S_ISCHR(os.lstat(str(dev) + ".nc").st_mode)
    assert _temporaries(tmp_path) == []


def test_a_symbolic_link_is_followed_and_kept(tmp_path):
    (tmp_path / "real").mkdir()
    target = tmp_path / "real" / "a.txt"
    target.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_text(link, "new")
    assert link.is_symlink() and target.read_text() == "new" and _temporaries(tmp_path) == []


def test_a_name_longer_than_the_file_system_allows_is_one_line(tmp_path, capsys):
    long = tmp_path / ("a" * 300 + ".npz")
    with pytest.raises(OutputError, match=r"is 304 bytes long, more than the 255 a file name may have"):
        check_output_path(long)
    assert main(["simulate", *SETS, "--out", str(long)]) == 2
    assert "bytes long" in _one_line(capsys.readouterr().err)
    assert main(["simulate", str(tmp_path / ("b" * 300 + ".toml"))]) == 2
    assert "a file name is too long" in _one_line(capsys.readouterr().err)
    assert list(tmp_path.iterdir()) == []


def test_a_name_close_to_the_limit_is_written_through_a_shorter_temporary_name(tmp_path):
    name = "c" * 250 + ".txt"  # fits; ".<name>.<pid>-<random>.tmp.txt" would not
    write_text(tmp_path / name, "data")
    assert (tmp_path / name).read_text() == "data" and _temporaries(tmp_path) == []


@pytest.mark.parametrize("n", [0, 1, 4096, 100_000], ids=lambda n: f"byte-{n}")
def test_a_writer_that_fails_at_byte_n_keeps_the_old_file(tmp_path, n):
    target = tmp_path / "run.npz"
    target.write_bytes(b"old")
    with pytest.raises(OutputError, match=r"could not write run file .*run\.npz: no space left on the device \(the "
                                          r"previous file, if any, is unchanged\)"):
        with atomic_path(target, "run file") as tmp, open(tmp, "wb") as fh:
            fh.write(b"n" * n)
            raise OSError(errno.ENOSPC, "No space left on device")
    assert target.read_bytes() == b"old" and _temporaries(tmp_path) == []


def test_a_folder_given_as_the_file_suggests_a_name_of_its_kind(tmp_path, capsys):
    (tmp_path / "dir.nc").mkdir()
    assert main(["sweep", *SETS, "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error",
                 "--out", str(tmp_path / "dir.nc")]) == 2
    line = _one_line(capsys.readouterr().err)
    assert "is a folder: give a file name inside it, e.g." in line and line.endswith("dir.nc/sweep.nc")
    assert main(["simulate", *SETS, "--out", str(tmp_path)]) == 2
    assert _one_line(capsys.readouterr().err).endswith(f"e.g. {tmp_path / 'run.npz'}")


def test_a_read_only_folder_is_one_line_for_every_command_that_writes(read_only, capsys):
    with pytest.raises(OutputError, match=r"read-only file system|is not writable"):
        write_text(read_only / "old.txt", "new")
    for argv in (["simulate", *SETS, "--out", str(read_only / "run.npz")],
                 ["sweep", *SETS, "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error",
                  "--out", str(read_only / "s.nc")],
                 ["figures", "--out", str(read_only / "figs")],
                 ["verify", "--out", str(read_only / "report")],  # refused before the ledger
                 ["report", "--skip-notebooks", "--out", str(read_only / "report")]):
        assert main(argv) == 2, argv
        line = _one_line(capsys.readouterr().err)
        assert "read-only" in line or "not writable" in line, line
    assert (read_only / "old.txt").read_text() == "old" and sorted(p.name for p in read_only.iterdir()) == ["old.txt"]


def test_a_full_file_system_is_one_line_and_the_old_file_stays(small_fs):
    with pytest.raises(OutputError, match="no space left on the device"):
        write_bytes(small_fs / "old.txt", b"x" * 200_000)
    assert (small_fs / "old.txt").read_text() == "old" and _temporaries(small_fs) == []


def test_a_library_writer_on_a_full_file_system_is_said_in_our_words(small_fs):
    xr = pytest.importorskip("xarray")
    from teleop_analysis.sim.study import write_dataset

    ds = xr.Dataset({"v": (("a",), np.random.default_rng(0).normal(size=50_000))})
    with pytest.raises(OutputError, match=r"could not write results file .*: no space left on the device"):
        write_dataset(ds, small_fs / "old.txt")
    assert (small_fs / "old.txt").read_text() == "old" and _temporaries(small_fs) == []


def test_inputs_are_regular_files_read_up_to_a_limit(tmp_path):
    with pytest.raises(ValueError, match="is a character device, not a regular file"):
        read_input("/dev/zero", "scenario file")
    big = tmp_path / "big.toml"
    big.write_bytes(b"#" * 2000)
    with pytest.raises(ValueError, match=r"is larger than the 1000 bytes such a file may have"):
        read_input(big, "scenario file", limit=1000)


# --- kill -9 at random points ---------------------------------------------------------------------------------


def _kill_at(argv, seconds, cwd):
    proc = subprocess.Popen([*CLI, *argv], cwd=cwd,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        proc.wait(timeout=seconds)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    return proc.returncode


def test_kill_9_at_random_points_of_simulate_never_leaves_a_bad_run(tmp_path):
    from teleop_analysis.sim import Results

    out = tmp_path / "run.npz"
    argv = ["simulate", *SETS, "--out", str(out)]
    assert main(argv) == 0
    good = out.read_bytes()
    rng = random.Random(23)
    for _ in range(2):  # the process start takes most of the time: the kills fall before, during or after writes
        _kill_at(argv, rng.uniform(0.5, 4.0), tmp_path)
        assert out.read_bytes() == good, "the file under its final name is the previous run, whole"
        Results.load(out)
    assert main(argv) == 0  # the next run removes what the killed ones left
    assert out.read_bytes() == good and _temporaries(tmp_path) == []


def test_kill_9_at_a_random_point_of_a_sweep_then_resume_gives_the_same_file(tmp_path):
    out, fresh = tmp_path / "s.nc", tmp_path / "fresh.nc"
    argv = ["sweep", *SETS, "--grid", "defaults.gain=5:12:8", "--metric", "final-sync-error", "--out"]
    assert main([*argv, str(fresh)]) == 0
    _kill_at([*argv, str(out)], random.Random(5).uniform(1.0, 5.0), tmp_path)
    assert not out.exists() or out.read_bytes() == fresh.read_bytes()
    assert main([*argv, str(out)]) == 0
    assert out.read_bytes() == fresh.read_bytes(), "the resumed sweep wrote the file a fresh one writes"
    assert not (tmp_path / "s.nc.partial").exists() and _temporaries(tmp_path) == []


def test_kill_9_at_a_random_point_of_a_report_leaves_no_page_over_a_newer_ledger(tmp_path):
    import json

    out = tmp_path / "report"
    out.mkdir()
    (out / "index.html").write_text("<html>an older report</html>")
    _kill_at(["report", "--skip-notebooks", "--jobs", "1", "--out", str(out)], random.Random(7).uniform(2.0, 8.0),
             tmp_path)
    index = out / "index.html"
    assert (index.exists() and "older" in index.read_text()) or (out / "INCOMPLETE").is_file(), \
        "either the report had not started, or its folder says it is incomplete"
    for path in out.rglob("*.json"):
        if not path.name.startswith("."):
            json.loads(path.read_text())  # every file under its final name is whole


def _children(pid: int) -> list[int]:
    """The pids whose parent is `pid` (from /proc)."""
    out = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            fields = dict(line.split(":\t", 1) for line in status.read_text().splitlines() if ":\t" in line)
        except OSError:  # the process ended while being read
            continue
        if fields.get("PPid", "").strip() == str(pid):
            out.append(int(status.parent.name))
    return out


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the process table from /proc")
def test_a_report_killed_outright_takes_its_workers_with_it(tmp_path):
    """kill -9 leaves the report no chance to shut its pool down: each worker watches its parent and leaves with it
    (before, every killed report left a worker of 150 to 540 MB waiting forever). Bounded waits, not timings: the
    worker is looked for until it exists (at most 120 s), and its end awaited for at most 60 s."""
    proc = subprocess.Popen([*CLI, "report", "--skip-notebooks", "--jobs", "1", "--out", str(tmp_path / "report")],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        workers = []
        for _ in range(1200):
            workers = [p for p in _children(proc.pid)
                       if b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()] if proc.poll() is None else []
            if workers or proc.poll() is not None:
                break
            time.sleep(0.1)
        assert workers, "the report started no worker"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
    for _ in range(600):
        alive = [p for p in workers if Path(f"/proc/{p}").exists() and "Z" not in _state(p)]
        if not alive:
            break
        time.sleep(0.1)
    assert not alive, f"worker(s) {alive} outlived the killed report"


def _state(pid: int) -> str:
    try:
        return next(line for line in Path(f"/proc/{pid}/status").read_text().splitlines() if line.startswith("State"))
    except (OSError, StopIteration):
        return "Z"


# --- the partial folder of a sweep ----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_study():
    from teleop_analysis.sim.study import parse_grid, plan_study

    return plan_study(None, parse_grid(["defaults.gain=5:12:4"]), ["final-sync-error"], LINEAR, chunk=1)


def _run(plan, out, **kw):
    from teleop_analysis.sim.study import run_study

    said = []
    ds = run_study(plan, out=out, say=said.append, **kw)
    return ds, said


class _Interrupted(Engine):
    """The local engine, interrupted (as by Ctrl-C) after its last chunk, before the study writes its file."""

    name = "interrupted"

    def run_many(self, work):
        yield from LocalEngine().run_many(work)
        raise KeyboardInterrupt


def _damage(partial: Path, how: str, plan) -> str:
    chunk = partial / "chunk-000001.npz"
    data = bytearray(chunk.read_bytes())
    if how == "flipped-byte":
        data[len(data) // 2] ^= 0xFF
        chunk.write_bytes(bytes(data))
        return "chunk-000001.npz"
    if how == "random-bytes":
        chunk.write_bytes(np.random.default_rng(1).bytes(len(data)))
        return "chunk-000001.npz"
    if how == "truncated":
        chunk.write_bytes(bytes(data[:40]))
        return "chunk-000001.npz"
    if how == "empty-folder":
        chunk.unlink()
        chunk.mkdir()
        return "chunk-000001.npz was an empty folder"
    if how == "extra-chunk":
        (partial / "chunk-000099.npz").write_bytes(bytes(data))
        return "chunk-000099.npz is not a chunk of this study"
    if how == "left-temporary":
        (partial / ".chunk-000002.npz.999999-abcdefgh.tmp.npz").write_bytes(b"half")
        return ""
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["flipped-byte", "random-bytes", "truncated", "empty-folder", "extra-chunk",
                                 "left-temporary"])
def test_a_damaged_chunk_is_named_and_recomputed(tmp_path, small_study, how):
    out = tmp_path / "s.nc"
    fresh, _ = _run(small_study, None)
    partial = tmp_path / "s.nc.partial"
    with pytest.raises(KeyboardInterrupt):
        _run(small_study, out, engine=_Interrupted())  # every chunk saved, the file not yet written
    assert len(list(partial.glob("chunk-*.npz"))) == 4 and not out.exists()
    said_of = _damage(partial, how, small_study)
    ds, said = _run(small_study, out)
    np.testing.assert_array_equal(ds["final-sync-error"].values, fresh["final-sync-error"].values)
    if said_of:
        assert any(said_of in line and "run again" in line for line in said), said
    assert not partial.exists()


def test_a_folder_with_files_where_a_chunk_belongs_is_refused_and_nothing_deleted(tmp_path, small_study):
    partial = tmp_path / "s.nc.partial"
    (partial / "chunk-000001.npz").mkdir(parents=True)
    (partial / "chunk-000001.npz" / "mine.txt").write_text("a user's file")
    with pytest.raises(ValueError, match=r"chunk-000001\.npz is a folder where a finished chunk belongs: move it"):
        _run(small_study, tmp_path / "s.nc")
    assert (partial / "chunk-000001.npz" / "mine.txt").read_text() == "a user's file"


def test_a_chunk_of_another_study_is_never_used_even_without_a_manifest(tmp_path, small_study):
    from teleop_analysis.sim.study import parse_grid, plan_study

    out = tmp_path / "s.nc"
    other = plan_study(None, parse_grid(["defaults.gain=5:12:4"]), ["final-sync-error"],
                       [*LINEAR, "simulation.horizon=3.0"], chunk=1)
    from teleop_analysis.sim.checkpoint import Checkpoint

    store = Checkpoint(out, other.fingerprint(), {i: np.array([i]) for i in range(4)}, 1)
    store.open()
    store.save(0, np.array([[1.0]]), np.array([3.0]))
    store.close()
    (tmp_path / "s.nc.partial" / "manifest.json").unlink()  # as an interrupted removal can leave it
    with pytest.raises(ValueError, match=r"holds the chunks of another study \(chunk-000000\.npz\): run with "
                                         r"--restart to discard them"):
        _run(small_study, out)
    ds, _ = _run(small_study, out, resume=False)  # --restart: discarded, started over
    fresh, _ = _run(small_study, None)
    np.testing.assert_array_equal(ds["final-sync-error"].values, fresh["final-sync-error"].values)


def test_a_second_study_on_the_same_out_is_refused_while_the_first_runs(tmp_path, small_study):
    partial = tmp_path / "s.nc.partial"
    partial.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", textwrap.dedent(f"""
        import fcntl, sys, time
        fh = open({str(partial / 'lock')!r}, "a+")
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        fh.write("4242"); fh.flush()
        print("locked", flush=True)
        time.sleep(120)
    """)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        with pytest.raises(ValueError, match=r"s\.nc\.partial is in use by another sweep \(process 4242\) writing "
                                             r"s\.nc: wait for it to finish"):
            _run(small_study, tmp_path / "s.nc")
    finally:
        holder.kill()
        holder.wait(timeout=30)
    ds, _ = _run(small_study, tmp_path / "s.nc")  # the lock went with its process
    assert (tmp_path / "s.nc").exists() and not partial.exists()


# --- schedulers -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("address,match", [
    ("foo", r"--scheduler 'foo' is not an address \[tcp://\]HOST:PORT"),
    ("tcp://host", r"is not an address \[tcp://\]HOST:PORT"),
    ("tcp://host:99999", r"the port must be from 1 to 65535"),
    ("http://host:8786", r"the scheme http:// is not one of tcp://"),
], ids=["no-port", "scheme-no-port", "port", "scheme"])
def test_a_malformed_scheduler_address_is_refused_at_once(tmp_path, capsys, address, match):
    assert main(["sweep", *SETS, "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error", "--engine", "dask",
                 "--scheduler", address, "--out", str(tmp_path / "s.nc")]) == 2
    captured = capsys.readouterr()
    assert "sweeping" not in captured.out
    assert __import__("re").search(match, _one_line(captured.err))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_scheduler_that_refuses_is_one_line_before_planning(tmp_path, capsys):
    pytest.importorskip("distributed")
    port = _free_port()
    assert main(["sweep", *SETS, "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error", "--engine", "dask",
                 "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "s.nc")]) == 2
    captured = capsys.readouterr()
    line = _one_line(captured.err)
    assert f"no Dask scheduler answered at tcp://127.0.0.1:{port} (connection refused; the connect timeout is 10 s)" \
        in line and "sweeping" not in captured.out


def test_a_service_that_is_not_dask_is_named_so(tmp_path, capsys):
    pytest.importorskip("distributed")
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(4)
    port = server.getsockname()[1]

    def serve():
        with contextlib.suppress(OSError):
            while True:
                conn, _ = server.accept()
                conn.sendall(b"\xff" * 64 + b"HTTP/1.0 200 OK\r\n\r\n")  # read by Dask as a frame of 2^64 bytes

    threading.Thread(target=serve, daemon=True).start()
    try:
        assert main(["sweep", *SETS, "--grid", "defaults.gain=5:6:2", "--metric", "final-sync-error", "--engine",
                     "dask", "--scheduler", f"tcp://127.0.0.1:{port}", "--timeout", "5",
                     "--out", str(tmp_path / "s.nc")]) == 2
    finally:
        server.close()
    assert f"tcp://127.0.0.1:{port} answered, but not as a Dask scheduler" in _one_line(capsys.readouterr().err)


# --- Dask workers killed, Ctrl-C --------------------------------------------------------------------------------


def _children(pid: int) -> list[int]:
    """The worker processes (spawned by the nannies) of process `pid`."""
    out = subprocess.run(["ps", "-ww", "-o", "pid=,args=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(line.split()[0]) for line in out.splitlines() if "spawn_main" in line]


DASK_SWEEP = ["sweep", *SETS, "--set", "simulation.horizon=100", "--grid", "defaults.gain=5:12:48", "--metric",
              "final-sync-error"]


def _sweep_process(tmp_path, out):
    return subprocess.Popen([*CLI, *DASK_SWEEP, "--engine", "dask", "--workers", "2", "--out", str(out)],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _wait_for_a_chunk(proc, out, seconds=300):
    """The workers of a sweep once it has finished a chunk (so the cluster runs), or [] if it ended first."""
    deadline = time.monotonic() + seconds
    partial = out.with_name(out.name + ".partial")
    while time.monotonic() < deadline and proc.poll() is None:
        if any(partial.glob("chunk-*.npz")):
            return _children(proc.pid)
        time.sleep(0.05)
    return []


@pytest.mark.slow
def test_all_workers_killed_at_once_lose_nothing(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "s.nc"
    proc = _sweep_process(tmp_path, out)
    workers = _wait_for_a_chunk(proc, out)
    if not workers:
        proc.communicate(timeout=300)
        pytest.skip("the sweep ended before its workers could be killed")
    for pid in workers:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)  # every worker at once: their nannies start new ones
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    fresh = tmp_path / "fresh.nc"
    assert main([*DASK_SWEEP, "--out", str(fresh)]) == 0
    assert out.read_bytes() == fresh.read_bytes(), "every chunk once: the file of an undisturbed sweep"


@pytest.mark.slow
def test_ctrl_c_on_a_dask_sweep_is_one_line_and_the_sweep_resumes(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "s.nc"
    proc = _sweep_process(tmp_path, out)
    if not _wait_for_a_chunk(proc, out):
        proc.communicate(timeout=300)
        pytest.skip("the sweep ended before Ctrl-C could reach it")
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: to every process of the command
    _, err = proc.communicate(timeout=300)
    if proc.returncode == 0:
        pytest.skip("the sweep finished before Ctrl-C reached it")
    assert proc.returncode == 130 and _one_line(err) == "teleop-analysis sweep: interrupted"
    assert (tmp_path / "s.nc.partial").is_dir() and not out.exists()
    assert main([*DASK_SWEEP, "--out", str(out)]) == 0
    assert not (tmp_path / "s.nc.partial").exists()
