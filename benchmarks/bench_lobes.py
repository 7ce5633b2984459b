"""Benchmark: stability lobes of the 2-DOF milling benchmark (Insperger & Stepan 2004).

Baseline (measured in the same run): a literal numpy port of the published first-order
semi-discretization loop (``_baseline_sd.py``): full 200 speeds x 100 depths grid, m = 40,
5-25 krpm, 0-10 mm, a/D = 0.05, down-milling.

Candidate: ``rotorlab.stability.lobes.lobes(model, speeds, 0.01)`` with its defaults: spectral
collocation on the cutting intervals, exact free flight, depth root-finding in lock-step over
all speeds, and error control (every boundary located again at a finer order; refined until
the estimate is within tol = 0.5 %). Also shown: the same path without error control.

Accuracy against a converged reference (spectral, p = 24 per cut, 100-point depth scan,
error control off): relative error of the first critical depth per speed (the baseline's
boundary is interpolated linearly between its grid points, which favours it), of every
boundary (islands and re-entry included) for the candidate, the largest error estimate the
candidate reports, and the fraction of the 200 x 100 grid whose stable/unstable label
differs from the reference.

Closed-loop and time-periodic diagrams (bundled boring configs of thesis chapter 8): wall
time of the error-controlled spectral lobes for the stationary bar with PD feedback (161
speeds), the rotating bar (17 speeds) and the oval bore (17 speeds).

Also: cost growth with the number of modes and with the discretisation order, and the time of
a single-mode turning lobe diagram (exact D-subdivision and spectral).

Run:  OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python benchmarks/bench_lobes.py [--quick]
The baseline is computed in 20 chunks of 10 speeds; the candidate diagram is timed after each
chunk (same machine load); the ratio is the baseline total over the candidate median.
``--quick`` runs only the first 2 chunks and scales the baseline time by 10 (a dry run; the
reported ratio is then an estimate and the baseline accuracy covers 5-7 krpm only).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from _baseline_sd import baseline_grid  # noqa: E402

from rotorlab.core.threads import single_threaded  # noqa: E402
from rotorlab.stability.benchmark_models import (  # noqa: E402
    insperger_benchmark,
    milling_model,
    orthogonal_turning_model,
)
from rotorlab.stability.lobes import _PointEvaluator, lobes  # noqa: E402
from rotorlab.stability.system import ModalStructure  # noqa: E402
from rotorlab.stability.tlusty import exact_critical_depth  # noqa: E402

SPEEDS = np.linspace(5e3, 25e3, 200)
DEPTHS = np.linspace(0.0, 10e-3, 100)


def first_boundary_from_grid(ss: np.ndarray, depths: np.ndarray) -> np.ndarray:
    """First depth where rho >= 1 on each grid row, linearly interpolated (m); NaN if none."""
    out = np.full(ss.shape[0], np.nan)
    for i, row in enumerate(ss):
        j = np.nonzero(row >= 1)[0]
        if j.size == 0:
            continue
        j = j[0]
        if j == 0:
            out[i] = depths[0]
            continue
        a, b = row[j - 1] - 1, row[j] - 1
        out[i] = depths[j - 1] + (depths[j] - depths[j - 1]) * (-a) / (b - a)
    return out


def errors(w: np.ndarray, w_ref: np.ndarray) -> dict:
    both = np.isfinite(w) & np.isfinite(w_ref)
    rel = np.abs(w[both] / w_ref[both] - 1)
    return {"median_rel": float(np.median(rel)), "p90_rel": float(np.quantile(rel, 0.9)),
            "max_rel": float(rel.max()), "nan_mismatch": int((np.isfinite(w) != np.isfinite(w_ref)).sum()),
            "min_depth_rel": float(abs(np.nanmin(w) / np.nanmin(w_ref) - 1))}


def all_errors(res, ref) -> dict:
    """Errors of every boundary of ``res`` against ``ref`` (same speeds, boundaries in order)."""
    w, wr = res.data["critical_depth_m"].values, ref.data["critical_depth_m"].values
    nb = max(w.shape[1], wr.shape[1])
    pad = lambda a: np.pad(a, ((0, 0), (0, nb - a.shape[1])), constant_values=np.nan)  # noqa: E731
    w, wr = pad(w), pad(wr)
    both = np.isfinite(w) & np.isfinite(wr)
    rel = np.abs(w[both] / wr[both] - 1)
    est = res.data["error_estimate"].values[np.isfinite(res.data["critical_depth_m"].values)]
    return {"n_boundaries": int(both.sum()), "median_rel": float(np.median(rel)), "max_rel": float(rel.max()),
            "count_mismatch": int((np.isfinite(w) != np.isfinite(wr)).sum()),
            "max_estimate": float(np.nanmax(est)) if est.size else None,
            "n_outside_tol": int((res.data["within_tolerance"].values[np.isfinite(res.data["critical_depth_m"].values)] == 0).sum())}


def timed(fn, repeat=1):
    best = np.inf
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return out, best


def multi_mode_model(n_modes: int):
    """2 directions x n_modes: the benchmark mode plus stiffer modes (f x 1.9^k, mass x 1.5^k)."""
    f = np.concatenate([922.0 * 1.9 ** np.arange(n_modes)] * 2)
    z = np.full(2 * n_modes, 0.011)
    psi = np.zeros((2, 2 * n_modes))
    psi[0, :n_modes] = 1 / np.sqrt(0.03993 * 1.5 ** np.arange(n_modes))
    psi[1, n_modes:] = psi[0, :n_modes]
    return milling_model(ModalStructure(f, z, psi), 6e8, 2e8, 0.05, 2, "down")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="baseline on 2 of 20 speed chunks (estimate)")
    ap.add_argument("--json", type=Path, default=None, help="write the figures to this JSON file")
    args = ap.parse_args(argv)
    model = insperger_benchmark(0.05, "down")
    res = {}
    with single_threaded():
        # warm-up (imports, first-call costs) outside the timings
        lobes(model, SPEEDS[:2], 0.01)
        baseline_grid(stx=1, sty=1, m=4)

        # ---- converged reference
        ref, t_ref = timed(lambda: lobes(model, SPEEDS, 0.01, order=24, n_scan=100, rtol=1e-9,
                                         error_control=False))
        w_ref = ref.data["min_depth_m"].values
        mask_ref = ref.stable_mask(DEPTHS)

        # ---- baseline and candidate, interleaved: the baseline grid is computed in chunks of
        # speeds and the candidate (complete diagram, default settings) is timed after each
        # chunk, so that both see the same machine load; ratio = baseline total / candidate median
        n_chunks = 2 if args.quick else 20
        per = SPEEDS.size // 20
        chunks, t_base, t_fast_all = [], 0.0, []
        for c in range(n_chunks):
            sp_c = SPEEDS[c * per:(c + 1) * per]
            ss_c, t_c = timed(lambda sp_c=sp_c: baseline_grid(stx=sp_c.size - 1, sty=99, m=40,
                                                              o_st=sp_c[0], o_fi=sp_c[-1]))
            chunks.append(ss_c)
            t_base += t_c
            fast, t_f = timed(lambda: lobes(model, SPEEDS, 0.01))
            t_fast_all.append(t_f)
        t_fast = float(np.median(t_fast_all))
        ss = np.concatenate(chunks)
        n_b = ss.shape[0]
        if args.quick:
            t_base *= 20 / n_chunks
        w_base = first_boundary_from_grid(ss, DEPTHS)
        w_ref_b = w_ref[:n_b]
        mask_base_err = float(((ss < 1) != mask_ref[:n_b]).mean())
        w_fast = fast.data["min_depth_m"].values
        mask_fast_err = float((fast.stable_mask(DEPTHS) != mask_ref).mean())
        nocontrol, t_nc = timed(lambda: lobes(model, SPEEDS, 0.01, error_control=False), repeat=3)

        res["milling"] = {
            "baseline_s": t_base, "candidate_s": t_fast, "candidate_min_s": float(min(t_fast_all)),
            "reference_s": t_ref,
            "speed_ratio": t_base / t_fast,
            "baseline_err": errors(w_base, w_ref_b), "candidate_err": errors(w_fast, w_ref),
            "candidate_all_boundaries": all_errors(fast, ref),
            "no_control_s": t_nc, "no_control_err": errors(nocontrol.data["min_depth_m"].values, w_ref),
            "no_control_all_boundaries": all_errors(nocontrol, ref),
            "baseline_grid_mislabel": mask_base_err, "candidate_grid_mislabel": mask_fast_err,
            "candidate_evaluations": fast.data.attrs["n_evaluations"],
            "reference_min_depth_mm": float(np.nanmin(w_ref) * 1e3),
            "reference_speed_at_min_rpm": float(SPEEDS[np.nanargmin(w_ref)]),
            "reference_n_pd_points": int((ref.data["boundary_type"].values == 2).sum()),
            "reference_n_hopf_points": int((ref.data["boundary_type"].values == 1).sum()),
            "quick": bool(args.quick),
        }

        # ---- cost growth with the number of modes (spectral, fixed p) and with the order
        sp50 = np.linspace(5e3, 25e3, 50)
        modes = {}
        for nm in (1, 2, 4, 8):
            mm = multi_mode_model(nm)
            r, t = timed(lambda mm=mm: lobes(mm, sp50, 0.01, order=10, n_scan=24))
            modes[nm] = {"time_s": t, "per_eval_us": 1e6 * t / r.data.attrs["n_evaluations"],
                         "state_dim": 4 * nm}
        res["modes"] = modes
        orders = {}
        for p in (6, 10, 16, 24):
            r, t = timed(lambda p=p: lobes(model, sp50, 0.01, order=p, n_scan=24))
            orders[f"spectral p={p}"] = {"time_s": t, "per_eval_us": 1e6 * t / r.data.attrs["n_evaluations"]}
        for m in (20, 40, 80):
            ev = _PointEvaluator(model, sp50[:5], "sd1", m)
            _, t = timed(lambda ev=ev: ev(np.arange(5), np.full(5, 2e-3)))
            orders[f"sd1 m={m}"] = {"per_eval_us": 1e6 * t / 5}
        res["orders"] = orders

        # ---- turning (single mode), thesis ch. 7 tool, 400-2400 rpm
        s = ModalStructure.single(50.0, 2e7, 2000.0)
        sp_t = np.linspace(400.0, 2400.0, 200)
        w_ex, t_ex = timed(lambda: exact_critical_depth(1e9, sp_t, s), repeat=3)
        tr, t_sp = timed(lambda: lobes(orthogonal_turning_model(s, 1e9), sp_t, 20 * w_ex.min(), n_scan=16))
        res["turning"] = {"exact_dsubdivision_s": t_ex, "spectral_s": t_sp,
                          "spectral_max_rel_err": float(np.nanmax(np.abs(tr.data["min_depth_m"].values / w_ex - 1)))}

        # ---- closed-loop and time-periodic diagrams (thesis chapter 8 configs)
        res["periodic"] = periodic_costs(args.quick)

    # ---- report
    m = res["milling"]
    print("\n2-DOF milling benchmark, a/D = 0.05 down-milling, 200 speeds 5-25 krpm, 0-10 mm")
    print(f"{'':34s}{'time (s)':>10s}{'ratio':>9s}{'median err':>12s}{'max err':>10s}{'grid mislabel':>15s}")
    be, ce = m["baseline_err"], m["candidate_err"]
    print(f"{'baseline SD1 m=40 grid 200x100':34s}{m['baseline_s']:10.2f}{1.0:9.1f}"
          f"{be['median_rel']:12.2%}{be['max_rel']:10.2%}{m['baseline_grid_mislabel']:15.2%}")
    print(f"{'rotorlab lobes (controlled, tol .5%)':34s}{m['candidate_s']:10.3f}{m['speed_ratio']:9.1f}"
          f"{ce['median_rel']:12.3%}{ce['max_rel']:10.3%}{m['candidate_grid_mislabel']:15.2%}")
    ne = m["no_control_err"]
    print(f"{'  same, error control off':34s}{m['no_control_s']:10.3f}{m['baseline_s'] / m['no_control_s']:9.1f}"
          f"{ne['median_rel']:12.3%}{ne['max_rel']:10.3%}")
    for k in ("candidate_all_boundaries", "no_control_all_boundaries"):
        a = m[k]
        print(f"  {k.replace('_', ' ')}: {a['n_boundaries']} boundaries, median {a['median_rel']:.2e}, "
              f"max {a['max_rel']:.2e}, count mismatch {a['count_mismatch']}, largest estimate "
              f"{a['max_estimate']}, outside tol {a['n_outside_tol']}")
    print(f"(candidate: median of {len(t_fast_all)} runs interleaved with the baseline chunks; "
          f"fastest {m['candidate_min_s']:.3f} s)")
    print(f"reference: min critical depth {m['reference_min_depth_mm']:.4f} mm at "
          f"{m['reference_speed_at_min_rpm']:.0f} rpm; boundary points Hopf {m['reference_n_hopf_points']}, "
          f"period doubling {m['reference_n_pd_points']}")
    print("\ncost vs number of modes (2 directions, spectral p = 10, 50 speeds)")
    for nm, v in res["modes"].items():
        print(f"  modes/direction {nm}: state {v['state_dim']:3d}  {v['time_s']:.3f} s  {v['per_eval_us']:.0f} us/eval")
    print("\ncost vs order")
    for k, v in res["orders"].items():
        print(f"  {k:16s} {v['per_eval_us']:9.0f} us per spectral-radius evaluation")
    t = res["turning"]
    print(f"\nturning lobe diagram (1 mode, 200 speeds): exact D-subdivision {t['exact_dsubdivision_s']:.3f} s, "
          f"spectral {t['spectral_s']:.3f} s (max rel err vs exact {t['spectral_max_rel_err']:.1e})")
    print("\nclosed-loop / time-periodic lobe diagrams (error-controlled spectral, bundled configs)")
    for k, v in res["periodic"].items():
        print(f"  {k:44s} {v['n_speeds']:4d} speeds  {v['time_s']:8.2f} s  max estimate {v['max_estimate']}")
    if args.json:
        args.json.write_text(json.dumps(res, indent=2))
    return res


def periodic_costs(quick: bool) -> dict:
    """Wall time of the bundled chapter-8 diagrams as ``rotorlab lobes`` runs them.

    Stationary bar (constant coefficients, with and without feedback): the config's exact
    frequency-domain method ("tlusty"); rotating bar and oval bore (time-periodic): the
    error-controlled spectral engine.
    """
    from rotorlab.machining.lobes import compute_lobes
    from rotorlab.machining.spec import LobesSpec

    data = Path(__file__).parents[1] / "src" / "rotorlab" / "data"
    sb = LobesSpec.from_toml(data / "lobes_boring_sb_ch8.toml", section="lobes")
    rb = LobesSpec.from_toml(data / "lobes_boring_rb_ch8.toml", section="lobes")
    cases = {
        "SB + PD feedback (tlusty)": sb.replace(process=sb.process.replace(
            controller={"kind": "pd", "kp": 0.0, "kd": 2.0e4})),
        "SB + PD^0.5 Oustaloup (tlusty)": sb.replace(process=sb.process.replace(
            controller={"kind": "fopd", "kp": 0.0, "kd": 2.0e3, "lam": 0.5})),
        "RB rotating bar, periodic (spectral)": rb,
        "SB oval bore, periodic (spectral)": sb.replace(n_speeds=17, method="spectral", process=sb.process.replace(
            ovality={"major_radius": 0.1, "minor_radius": 0.0999})),
    }
    out = {}
    for name, spec in cases.items():
        if quick:
            spec = spec.replace(n_speeds=5)
        r, t = timed(lambda spec=spec: compute_lobes(spec))
        b = r.summary()["boundaries"]
        out[name] = {"n_speeds": int(spec.n_speeds), "time_s": t, "max_estimate": b["max_error_estimate"]}
    return out


if __name__ == "__main__":
    main()
