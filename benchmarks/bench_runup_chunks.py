"""Benchmark: the run-up kernel in pieces (Ctrl-C safe, progress) against one compiled call.

The chapter-3 DMSDM run-up (0 -> 60 Hz in 15 s, ball bearing, 10 % crack, gravity, rtol 1e-9)
packed once, then integrated in the same process (a) in one call of the compiled kernel and
(b) in pieces of ~0.2 s with a Python callback between them, as ``simulate_runup`` does.
Prints both times, their ratio, the number of pieces, and checks the outputs are identical.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_runup_chunks.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def packed_case():
    """(P, y0, t_out, out_idx, stops, gains) of the chapter-3 run-up, via simulate_runup's own
    packing (the kernel call is intercepted)."""
    from rotorlab.data import path
    from rotorlab.rotor.runup import kernel as kr
    from rotorlab.rotor.runup.config import build_inputs
    from rotorlab.rotor.runup.simulate import simulate_runup

    model, runup, bearing, crack, ctrl, _ = build_inputs(path("chapter3_runup.toml"))
    captured = {}
    real = kr.run

    def grab(P, t0, y0, t_out, out_idx, stops, stop_gain, **kw):
        captured.update(args=(P, t0, y0, t_out, out_idx, stops, stop_gain), kw=kw)
        raise KeyboardInterrupt  # stop before integrating

    kr.run = grab
    try:
        simulate_runup(model, runup, bearing=bearing, crack=crack, controller=ctrl)
    except KeyboardInterrupt:
        pass
    finally:
        kr.run = real
    kw = {k: v for k, v in captured["kw"].items() if k not in ("chunk_steps", "between")}
    return captured["args"], kw


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    from rotorlab.rotor.runup import kernel as kr

    args, kw = packed_case()
    kr.run(*args, **kw)  # compile / load the cache
    kr.run(*args, **kw, chunk_steps=2000, between=lambda t, n: None)
    one, pieces, n_pieces = [], [], []
    for _ in range(a.repeat):
        t = time.perf_counter()
        ref = kr.run(*args, **kw)
        one.append(time.perf_counter() - t)
        calls = []
        t = time.perf_counter()
        got = kr.run(*args, **kw, chunk_steps=2000,
                     between=lambda tt, n, c=calls: c.append(tt))
        pieces.append(time.perf_counter() - t)
        n_pieces.append(len(calls) + 1)
        assert np.array_equal(ref[0], got[0]) and ref[3:] == got[3:]
    print(f"steps accepted: {ref[3]}")
    print(f"one call : {min(one):.3f} s (best of {a.repeat})")
    print(f"in pieces: {min(pieces):.3f} s, {n_pieces[0]} pieces")
    print(f"ratio pieces / one call: {min(pieces) / min(one):.3f}; outputs identical")


if __name__ == "__main__":
    main()
