"""``teleop-analysis sweep``: the help lists the metrics, bad grids end in one line, both engines write the same
file."""

import pytest

from teleop_analysis.cli import main

SETS = ["--set", 'simulation.level="linear"', "--set", 'simulation.method="expo-graded"', "--set",
        "simulation.horizon=1.0", "--set", "simulation.step=0.05", "--set", "operator.times=[0]", "--set",
        "operator.x=[0]", "--set", "operator.y=[0]"]
GRID = ["--grid", "defaults.gain=5:10:2", "--grid", "defaults.delay=0.4:0.5:2"]


def test_help_lists_every_metric_and_the_line_that_changes_on_a_cluster(capsys):
    from teleop_analysis.sim.metrics import metric_names

    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    out = capsys.readouterr().out
    assert all(name in out for name in metric_names())
    assert "--engine dask --scheduler tcp://HOST:8786" in out


def test_a_local_sweep_writes_netcdf_that_xarray_reads(tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "s.nc"
    assert main(["sweep", *SETS, *GRID, "--metric", "final-sync-error", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "4 points (2 x 2)" in text and str(out) in text
    with xr.open_dataset(out) as ds:
        assert ds["final-sync-error"].shape == (2, 2) and float(ds["final-sync-error"].max()) > 0


@pytest.mark.parametrize("args,match", [
    (["--grid", "defaults.gain=1:2:0"], "--grid defaults.gain: the axis is empty"),
    (["--grid", "defaults.gainz=1:2:2"], "--grid defaults.gainz=1: defaults: unknown key(s) ['gainz']"),
    (["--grid", "defaults.delay=-1:1:3"], "--grid defaults.delay=-1: defaults.delay must be a finite number >= 0"),
    (["--grid", "defaults.gain=1:2:2", "--scheduler", "tcp://127.0.0.1:8786"], "--scheduler names a Dask scheduler"),
    (["--grid", "defaults.gain=1:2:2", "--out", "x.csv"], "the results are netCDF"),
    (["--grid", "defaults.gain=1:2:2", "--timeout", "5"], "--timeout bounds the wait for a Dask cluster"),
    (["--grid", "defaults.gain=1:2:2", "--set", 'defaults.delay="0.5 + 0.1*sin(t)"'],
     "--grid point defaults.gain=2: settings.method: method 'expo-graded' integrates constant delays only"),
    (["--grid", "defaults.delay.seed=0:1:3", "--set", 'simulation.method="auto"', "--set",
      'defaults.delay={kind="packet-loss", period=0.04, latency=0.5}'],
     "--grid defaults.delay.seed=0.5: defaults.delay.seed must be a whole number >= 0, got 0.5"),
    (["--grid", "defaults.gain=1:2:100000001"], "NUM = 100,000,001 values on one axis, more than the 100,000"),
    (["--grid", "defaults.gain=1:2:100000", "--grid", "defaults.delay=0.1:1:100000"],
     "--grid: 10,000,000,000 points (100000 x 100000) of"),
], ids=["empty", "unknown-key", "rejected-value", "scheduler-without-dask", "not-netcdf", "timeout-without-dask",
        "method-of-constant-delays", "fractional-seed", "axis-too-long", "grid-beyond-memory"])
def test_bad_sweeps_end_in_one_line_before_any_run(args, match, tmp_path, capsys):
    argv = ["sweep", *SETS, "--metric", "final-sync-error", "--out", str(tmp_path / "s.nc"), *args]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err
    assert not (tmp_path / "s.nc").exists()


def test_a_sweep_over_a_packet_channel_says_how_accurate_every_point_is(tmp_path, capsys):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "seeds.nc"
    sets = ["--set", 'simulation.level="linear"', "--set", "simulation.horizon=1.0", "--set",
            'defaults.delay={kind="packet-loss", period=0.04, latency=0.5, jitter=0.1, loss=0.2, seed=1}']
    assert main(["sweep", *sets, "--grid", "defaults.delay.seed=1:3:3", "--metric", "final-sync-error",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "3 points (3), 3 plan(s) (time-varying delays: each point one run with its error estimate)" in text
    assert "tolerances (rtol 1e-08, atol 1e-08) met at 3 of 3 points" in text
    with xr.open_dataset(out) as ds:
        assert list(ds["defaults.delay.seed"].values) == [1.0, 2.0, 3.0] and bool(ds["tolerance_met"].all())
        # three seeds lose three sets of packets: three runs, not one
        assert len(set(ds["final-sync-error"].values.tolist())) == 3


@pytest.mark.slow
def test_the_dask_engine_on_a_local_cluster_writes_the_same_file(tmp_path, capsys):
    pytest.importorskip("distributed")
    local, remote = tmp_path / "local.nc", tmp_path / "dask.nc"
    base = ["sweep", *SETS, *GRID, "--metric", "final-sync-error"]
    assert main([*base, "--out", str(local)]) == 0
    assert main([*base, "--engine", "dask", "--workers", "2", "--timeout", "120", "--out", str(remote)]) == 0
    assert "engine dask" in capsys.readouterr().out
    assert remote.read_bytes() == local.read_bytes()  # the same numbers, the same attributes: the same bytes


def test_an_out_that_cannot_be_written_fails_before_any_run_and_a_foreign_checkpoint_is_refused(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    argv = ["sweep", *SETS, "--grid", "defaults.gain=1:2:2", "--metric", "final-sync-error", "--out"]
    assert main([*argv, str(blocker / "s.nc")]) == 2
    captured = capsys.readouterr()
    assert f"--out {blocker / 's.nc'}: {blocker} is a file, not a folder" in captured.err
    assert "sweeping" not in captured.out  # refused before planning
    partial = tmp_path / "s.nc.partial"
    partial.mkdir()
    (partial / "manifest.json").write_text("{not json")
    assert main([*argv, str(tmp_path / "s.nc")]) == 2
    assert "holds the chunks of another study" in capsys.readouterr().err
    assert not (tmp_path / "s.nc").exists()


PACKETS_SETS = ["--set", 'simulation.level="linear"', "--set", "simulation.horizon=1.0", "--set",
                "simulation.step=0.05", "--set",
                'defaults.delay={kind="packet-loss", period=0.02, latency=0.3, jitter=0.05, loss=0.2, seed=1}']
"""A packet channel whose arrivals are most of the mesh (225 of 241 steps at 2h)."""


def test_an_estimate_with_its_caveat_does_not_say_the_tolerances_are_met(tmp_path, capsys):
    """Where the breakpoints set the mesh Richardson can lie far below the error (benchmarks/README.md: 200x and
    more). A method without a partner on the same mesh (varying-lobatto whose steps are split 16 times already)
    then has no verdict: neither simulate nor sweep reads "met" from it, they say undecided and what would decide.
    varying-expo runs its partner (degree q + 2 on the same mesh) and says so, and varying-lobatto by default its own
    (every step split in two)."""
    lobatto = [*PACKETS_SETS, "--set", 'simulation.method={name = "varying-lobatto", subdivide = 16}',
               "--set", "simulation.rtol=1e-3", "--set", "simulation.atol=1e-3"]  # "met" by the estimate alone
    assert main(["simulate", *lobatto, "--out", str(tmp_path / "r.npz")]) == 0
    text = capsys.readouterr().out
    assert "atol 0.001 undecided (met by the estimate, which may lie far below the error here" in text
    assert "breakpoints set most of the mesh" in text and " met;" not in text
    assert main(["sweep", *lobatto, "--grid", "defaults.delay.seed=1:2:2", "--metric", "final-sync-error",
                 "--out", str(tmp_path / "s.nc")]) == 0
    assert "undecided at 2 of those: the delays' breakpoints set the mesh there" in capsys.readouterr().out
    expo = [*PACKETS_SETS, "--set", 'simulation.method="varying-expo"']
    assert main(["simulate", *expo, "--out", str(tmp_path / "e.npz")]) == 0
    text = capsys.readouterr().out
    assert "the same mesh at a higher order)" in text and "undecided" not in text
    split = [*PACKETS_SETS, "--set", 'simulation.method="varying-lobatto"']
    assert main(["simulate", *split, "--out", str(tmp_path / "l.npz")]) == 0
    text = capsys.readouterr().out
    assert "every step split in two (subdivide = 2; order 4)" in text and "undecided" not in text
