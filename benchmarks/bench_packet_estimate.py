"""The error estimate against the true error on a packet channel whose arrivals set the mesh (run on demand).

The network of ``bench_tolerance.py`` (the linear network (25)-(27) of Fig. 4, K = 10 1/s, N robots, t in [0, 10] s)
through its packet channel (samples every 0.04 s, latency 0.3 s + jitter 0.1 s, 20 % lost), run by ``varying-expo``
at several steps, each against the same method at ``0.05 / 64`` s. Where the runs at h and 2h share most of their
mesh (the arrivals), Richardson's estimate sees only the part of the error that shrinks with h; the estimate is
then the same mesh at degree q + 2 (``error_estimate_mesh``), which refines every step of it. This prints the
estimate beside the true error::

    .venv/bin/python benchmarks/bench_packet_estimate.py --robots 30
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from bench_tolerance import K, SAMPLE, T_END, _delay, _start  # noqa: E402
from teleop_analysis.scenario import Network, paper_graph  # noqa: E402
from teleop_analysis.sim import Settings, simulate  # noqa: E402


def _outputs(net, h):
    """Every node's outputs every SAMPLE s, the run's info, and its wall time."""
    t0 = time.perf_counter()
    res = simulate(net, Settings(horizon=T_END, step=h, method="varying-expo", save_every=int(round(SAMPLE / h))))
    values = np.stack([res.outputs[k] for k in res.nodes], 1).reshape(len(res.times), -1)
    return values, res.info, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=30)
    ap.add_argument("--steps", type=float, nargs="+", default=[0.05, 0.025, 0.0125, 0.00625])
    args = ap.parse_args(argv)
    g = paper_graph(args.robots, K, _delay("packet"))
    q0 = _start(args.robots)
    net = Network.from_graph(g, {k: tuple(q0[i]) for i, k in enumerate(g.names)})
    ref, info, sec = _outputs(net, SAMPLE / 64)
    print(f"N = {args.robots}, reference h = {SAMPLE / 64:g} s: estimate {info['error_estimate']:.1e}, "
          f"{info.get('mesh_steps')} mesh steps, {sec:.1f} s", flush=True)
    print("| h (s) | true error | estimate | caveat | mesh steps |")
    print("| --- | --- | --- | --- | --- |")
    for h in args.steps:
        values, info, _ = _outputs(net, h)
        print(f"| {h:g} | {float(np.abs(values - ref).max()):.2e} | {info['error_estimate']:.2e} | "
              f"{'yes' if 'error_estimate_caveat' in info else 'no'} | {info.get('mesh_steps')} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
