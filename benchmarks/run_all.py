"""``make bench``: the performance benchmarks at the sensor's size, and docs/performance.md.

Simulates (once, cached in ``bench_out/logs``) the demo's log (``mixed`` route, seed 0,
90 s, 400 × 3600: the log of docs/results.md's main table) and a 400 × 2000 one, runs

* ``bench_startup.py``    — ``fusionodom --help`` and ``fusionodom info LOG`` start-up;
* ``bench_stages.py``     — each stage side by side, with the reference workload;
* ``bench_end_to_end.py`` — the default run (scans/s, accuracy, profile, variants);
* ``bench_pose_graph.py`` — the pose-graph fuser's cost per step at 100 and 10,000;
* ``bench_learned.py``    — mask + DAVE-NN inference and training throughput;

reads the one-hour memory figure from ``benchmarks/results/soak.json`` (written by
``make bench-soak``, too slow for this budget), writes ``docs/performance.md``, and
compares every stage with ``benchmarks/baseline.json`` relative to the same run's
reference workload, printing each stage more than 20 % slower.

    python benchmarks/run_all.py [--update-baseline] [--with-legacy] [--quick]

``--with-legacy`` also runs the older estimator / fuser / simulator / accuracy
benchmarks (their figures are on docs/results.md; they take longer than 10 minutes
on a loaded 2-core machine). Timings depend on the machine and on what else runs on
it: compare numbers within one run, or relative to its reference workload.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = ROOT / "bench_out"
BASELINE = HERE / "baseline.json"
SOAK = HERE / "results" / "soak.json"
PAGE = ROOT / "docs" / "performance.md"
THRESHOLD = 1.20  # a stage this much slower relative to the reference is flagged

LEGACY = (
    ("simulator (scans/s at 400 x 3600, PNG writing included)", ["bench_sim.py"]),
    ("estimators (Fourier vs Masking-by-Moving, Doppler on 400 x 3600)", ["bench_estimators.py"]),
    ("fusers (ms per update) and KITTI evaluation", ["bench_fusers.py"]),
    ("estimator accuracy (synthetic and simulated routes)",
     ["accuracy_estimators.py", "--sim", "tunnel", "campus", "mixed", "wall"]),
)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")]))
    return env


def run(script: str, *args: str) -> float:
    """Run one benchmark script; returns its wall time (s)."""
    cmd = [sys.executable, str(HERE / script), *args]
    print(f"\n=== python benchmarks/{script} {' '.join(args)}", flush=True)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=_env())
    return time.perf_counter() - t0


def simulate_logs(quick: bool) -> dict[str, Path]:
    """The benchmark logs (simulated once; reused while the simulator is unchanged)."""
    from fusionodom.sim import SensorConfig, write_log

    specs = {
        "3600": ("mixed", 30.0 if quick else 90.0, 3600),
        "2000": ("mixed", 15.0, 2000),
    }
    logs = {}
    for key, (route, seconds, bins) in specs.items():
        path = OUT / "logs" / f"{route}_seed0_{seconds:g}s_400x{bins}"
        if not (path / "radar.timestamps").exists():
            print(f"simulating {path.name} ...", flush=True)
            write_log(path, route=route, duration_s=seconds, seed=0, force=True,
                      sensor=SensorConfig(num_azimuths=400, num_bins=bins))
        logs[key] = path
    return logs


# ---------------------------------------------------------------------- figures


def figures(res: dict) -> dict[str, float]:
    """Every compared figure (CPU s per call) by name, the reference included."""
    out = {}
    for name, t in res["stages"]["stages"].items():
        out[f"stage: {name}"] = t["cpu_median_s"]
    for name, t in res["e2e"]["variants"].items():
        out[f"end to end 400×3600, {name}"] = t["cpu_median_s"]
    for shape, f in res["e2e"]["full"].items():
        out[f"end to end {shape}, full log"] = f["cpu_ms_per_scan"] / 1e3
    return out


REFERENCE = "stage: reference workload"


def regression(now: dict[str, float], base: dict | None) -> list[str]:
    """Lines naming each figure more than 20 % slower relative to the reference."""
    if not base:
        return ["no benchmarks/baseline.json yet: run with --update-baseline to create it"]
    ref_now, ref_base = now[REFERENCE], base["figures"][REFERENCE]
    lines = []
    for name, t in now.items():
        if name == REFERENCE or name not in base["figures"]:
            continue
        rel = (t / ref_now) / (base["figures"][name] / ref_base)
        if rel > THRESHOLD:
            lines.append(f"SLOWER {name}: {rel:.2f}× the baseline, relative to the reference")
    return lines or [f"no figure more than {THRESHOLD - 1:.0%} slower than the baseline "
                     f"(relative to the reference workload; baseline of {base['date']})"]


# ---------------------------------------------------------------------- page


def _row(*cells: object) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _ms(t: dict) -> str:
    return f"{t['median_s'] * 1e3:.2f} [{t['q1_s'] * 1e3:.2f}–{t['q3_s'] * 1e3:.2f}]"


def write_page(res: dict, reg: list[str], started: str, wall_s: float, load: tuple) -> None:
    m = res["stages"]["machine"]
    st = res["stages"]["stages"]
    e2e = res["e2e"]
    full = e2e["full"]
    s3600 = next((v for k, v in full.items() if k.endswith("3600")), None)
    doppler = {k: v for k, v in st.items() if k.startswith("Doppler stage alone")}
    startup = res["startup"]
    pg = res["pose_graph"]
    L = []
    add = L.append
    add("# Performance")
    add("")
    add("Written by `make bench` (`python benchmarks/run_all.py`); every figure below comes "
        "from that one run unless its own command is given. Medians with the interquartile "
        "range in brackets; *cpu* is the CPU time of the benchmark process (all its threads).")
    add("")
    add(f"- run: {started}, {wall_s / 60:.1f} min wall clock")
    add(f"- machine: {m['cpu']}, {m['cores']} cores, torch {m['torch']} "
        f"(stages timed with {m['torch_threads']} torch thread(s)), numpy {m['numpy']}, "
        f"Python {m['python']}")
    add(f"- load average (1 min) at start / end: {load[0]:.2f} / {load[1]:.2f} — this machine is "
        "**shared** with other jobs: wall times move with their load, CPU times much less. "
        "Ratios are measured side by side (round robin) in this run.")
    add("")
    add("## Targets of issue 14")
    add("")
    add(_row("target", "measured", "met?"))
    add(_row("---", "---", "---"))
    if s3600:
        quiet = 1e3 / s3600["cpu_ms_per_scan"]
        add(_row("end to end, 400×3600, ≥ 40 scans/s",
                 f"{s3600['scans_per_s']:.1f} scans/s wall ({s3600['cpu_ms_per_scan']:.1f} ms "
                 f"CPU/scan, i.e. {quiet:.1f} scans/s if the CPU were ours alone)",
                 "yes" if s3600["scans_per_s"] >= 40 else
                 f"**no**: {40 / s3600['scans_per_s']:.1f}× short in wall time, "
                 f"{40 / quiet:.2f}× in CPU time (see *where the time goes*)"))
    for label in ("fusionodom --help", "fusionodom info LOG"):
        t = startup[label]
        add(_row(f"`{label}` < 0.5 s", f"{t['median_s']:.3f} s wall, {t['cpu_median_s']:.3f} s "
                 f"CPU; imports {', '.join(t['heavy_modules']) or 'no heavy module'}",
                 "yes" if t["median_s"] < 0.5 else
                 ("wall **no**, CPU yes" if t["cpu_median_s"] < 0.5 else "**no**")))
    for name, t in doppler.items():
        at_2000 = "400×2000" in name
        add(_row(f"{name.replace('Doppler stage alone ', 'Doppler alone ')}"
                 + (" ≥ 50 scans/s (2× the C++ peer's 25)" if at_2000 else " (reported)"),
                 f"{t['per_s']:.1f} scans/s wall, {1 / t['cpu_median_s']:.1f} by CPU time",
                 ("—" if not at_2000 else "yes" if t["per_s"] >= 50 else
                  ("wall **no**, CPU yes" if 1 / t["cpu_median_s"] >= 50 else "**no**"))))
    soak = res.get("soak")
    if soak and "1000" in soak["probes"]:
        p = soak["probes"]
        last = max(p, key=int)
        g = 100 * (p[last]["peak_rss_mib"] / p["1000"]["peak_rss_mib"] - 1)
        add(_row("memory flat over an hour (peak RSS within 5 %, 1,000 → 14,000 scans)",
                 f"{p['1000']['peak_rss_mib']:.0f} → {p[last]['peak_rss_mib']:.0f} MiB after "
                 f"{int(last):,} scans ({g:+.1f} %)",
                 ("yes" if abs(g) <= 5 else "**no**")
                 + ("" if last == "14000" else f" (so far: last probe {int(last):,} scans)")))
    else:
        add(_row("memory flat over an hour", "not measured (run `make bench-soak`)", "—"))
    if "cpu_ratio_10000_over_100" in pg:
        a, b = pg["probes"]["100"], pg["probes"]["10000"]
        add(_row("pose-graph cost per step flat (step 10,000 vs 100)",
                 f"CPU {a['cpu_median_ms']:.2f} → {b['cpu_median_ms']:.2f} ms/step "
                 f"({pg['cpu_ratio_10000_over_100']:.2f}×); wall {a['median_ms']:.2f} → "
                 f"{b['median_ms']:.2f} ms ({pg['ratio_10000_over_100']:.2f}×)",
                 "yes" if pg["cpu_ratio_10000_over_100"] < 1.2 else "**no**"))
    add(_row("`make bench` under 10 minutes", f"{wall_s / 60:.1f} min (load average "
             f"{load[0]:.1f} → {load[1]:.1f} on 2 cores)",
             "yes" if wall_s < 600 else "**no** on this loaded machine"))
    add("")
    add("## End to end: `correlative` + `doppler` + `softmax`, PNG decoding included")
    add("")
    add("Whole logs, after a 3-scan warm-up, torch threads "
        f"{s3600['threads'] if s3600 else '?'}, read-ahead 2 (the next scans are decoded in a "
        "background thread, `fusionodom/io/prefetch.py`). Accuracy: KITTI metrics of the run "
        "against the log's ground truth; the 400×3600 log is the one of docs/results.md's main "
        "table (`fusionodom demo`: mixed route, seed 0, 90 s), so its `softmax` row there "
        "should read the same.")
    add("")
    add(_row("log", "scans", "scans/s (wall)", "CPU ms/scan", "trans. err %", "rot. err °/km",
             "catastrophic"))
    add(_row(*["---"] * 7))
    for shape, f in full.items():
        a = f["accuracy"]
        add(_row(shape, f["scans"], f"{f['scans_per_s']:.1f}", f"{f['cpu_ms_per_scan']:.1f}",
                 f"{a.get('translation_error_pct', float('nan')):.2f}",
                 f"{a.get('rotation_error_deg_per_km', float('nan')):.2f}",
                 a.get("catastrophic_frames", "—")))
    add("")
    add("Variants on the first scans of the 400×3600 log, side by side (round robin):")
    add("")
    add(_row("torch threads, read-ahead", "scans/s (wall)", "ms/scan wall", "CPU ms/scan"))
    add(_row(*["---"] * 4))
    for name, t in e2e["variants"].items():
        add(_row(name, f"{t['per_s']:.1f}", _ms(t), f"{t['cpu_median_s'] * 1e3:.1f}"))
    add("")
    add("## Per stage (same run)")
    add("")
    add("`python benchmarks/bench_stages.py`: each stage on real-size scans of the logs "
        "above; streams process each scan once (the estimators cache per-scan work).")
    add("")
    add(_row("stage", "ms (wall) [IQR]", "CPU ms", "per second (wall)"))
    add(_row(*["---"] * 4))
    for name, t in st.items():
        add(_row(name, _ms(t), f"{t['cpu_median_s'] * 1e3:.2f}", f"{t['per_s']:.1f}"))
    add("")
    for name, r in res["stages"]["ratios"].items():
        add(f"- {name}: **{r:.1f}×** (median wall times, side by side)")
    add("")
    if s3600:
        add("## Where the time goes (400×3600, CPU per scan)")
        add("")
        total = s3600["cpu_ms_per_scan"]
        def stage(prefix: str) -> float | None:
            t = next((v for k, v in st.items() if k.startswith(prefix)), None)
            return None if t is None else t["cpu_median_s"] * 1e3

        # The Doppler fit of a scan is computed once and shared by the `doppler`
        # estimator and the correlative de-skew: each stream alone includes it, so it is
        # its own part here and subtracted from both.
        fit = stage("Doppler stage alone 400×3600") or 0.0
        corr, dop, soft = (stage("estimator 'correlative'"), stage("estimator 'doppler'"),
                           stage("fuser 'softmax'"))
        parts = {
            "PNG decode": stage("PNG decode 400×3600"),
            "Doppler velocity fit (radial + fit; shared by both estimators)": fit,
            "correlative beyond the fit (image, de-skew, refine, lookahead, matcher, profiles)":
                None if corr is None else max(corr - fit, 0.0),
            "doppler beyond the fit (interval, grid)":
                None if dop is None else max(dop - fit, 0.0),
            "softmax fuser": soft,
        }
        add(_row("part", "CPU ms/scan", "share of the end-to-end CPU time"))
        add(_row(*["---"] * 3))
        acc = 0.0
        for name, ms in parts.items():
            if ms is None:
                continue
            acc += ms
            add(_row(name, f"{ms:.1f}", f"{100 * ms / total:.0f} %"))
        add(_row("rest (pipeline, bookkeeping, read-ahead thread)", f"{total - acc:.1f}",
                 f"{100 * (total - acc) / total:.0f} %"))
        add(_row("**end to end**", f"{total:.1f}", "100 %"))
        add("")
        add("With the read-ahead the decoding runs on the second core, so on a machine of "
            "our own the wall time per scan approaches the CPU time of the other parts; "
            "40 scans/s needs 25 ms per scan.")
        add("")
    add("## What makes it faster, and what to set")
    add("")
    add("- **Read-ahead** (`Pipeline.run(read_ahead=2)`, `fusionodom/io/prefetch.py`): the "
        "next scans are decoded in a background thread (OpenCV releases the GIL), so PNG "
        "decoding overlaps the estimators. Trajectories are bit-identical with and without "
        "it (checked in every run of this benchmark and in `tests/test_prefetch.py`).")
    add("- **Only the bins inside the Cartesian image** are converted and padded by "
        "`polar_rows_to_cartesian` (a 256² image at 0.25 m/px reaches 45 m of the 158 m row): "
        "`radar/cartesian.py:cartesian_bins`; bit-identical images "
        "(`tests/test_cartesian_crop.py`).")
    add("- The cached remap table (already in place) against the table recomputed per scan: "
        "the ratio above.")
    add("- `row_pair_shifts`: the rows' norms in one fused pass instead of square + sum + "
        "sqrt (float32 noise only: shifts differ by < 1e-4 bins).")
    add("- **Torch threads**: on a machine whose cores are busy with other work, torch's "
        "default of one thread per core makes its OpenMP workers spin against the other "
        "processes (the `threads=2` rows above: several times the CPU time per scan). Use "
        "`torch.set_num_threads(1)` (or `OMP_NUM_THREADS=1`) when the machine is shared; the "
        "read-ahead thread then uses the second core.")
    add("- **The matcher's grid** (`cart_pixels`, default 384 px at 0.333 m/px since the "
        "eighth session; 256 px at 0.5 m/px before): the finer grid is what met issue 12's "
        "per-frame targets (docs/estimators.md, \"Eighth session\"). Its cost is the "
        "`matcher N²` rows above (features + match at 256, 384 and 512 px, this run) and, "
        "for the whole correlative stage with its de-skew, refine and lookahead, CPU ms per "
        "scan 52–66 at 256 px, 84–108 at 384 px, 149–171 at 512 px (`ablation_matcher.py "
        "--routes campus mixed --seed 1 --variants 0 1 2 3 4 5 6 7 36 16 --decompose`, one "
        "round robin, docs/estimators.md). "
        "`--set correlative:cart_pixels=256 --set correlative:covariance_temperature=0.002` "
        "gives the previous default exactly. What the matcher's other options cost (the "
        "conditioning, the sub-pixel peak, the de-skew with its refine pass and lookahead): "
        "the CPU column of the ablation table in docs/estimators.md (\"Ablation with the "
        "current defaults\"): without the de-skew the stage takes 32–38 ms per scan, "
        "without the refine pass and lookahead 47–57, with everything 84–108.")
    add("- **One-scan lookahead of the correlative de-skew** (`deskew.lookahead`, default 1; "
        "docs/estimators.md): in log replay each scan is de-skewed with its own sweep's yaw "
        "rate, read from the pairs on both sides of it. It costs one more image and match "
        "per scan (measured in docs/estimators.md: +24–37 ms CPU for the matcher, 1.4–1.7×; "
        "+14–44 % for the correlative stream with its Doppler fit) and one scan (0.25 s) "
        "of latency; "
        "`deskew.lookahead=0` gives the causal matcher (yaw RMS 0.114° / 0.138° instead of "
        "0.068° / 0.081° on campus / mixed seed 1). Streaming callers (`Pipeline.step`, the "
        "replay environment's agent) get the causal estimates anyway.")
    add("- **Doppler bearing correction** (`RadialSettings.beam_width_deg`, default 1.8; "
        "docs/estimators.md, issue 9): each pair's measurement is attributed to the "
        "power-weighted bearing of its returns, which removed the tunnel's v_x scale bias "
        "(−0.126 % → −0.016 %, seed 3). When it landed it cost about half the radial stage "
        "again (51 → 79 ms CPU per 400×3600 scan) and made the Doppler-alone 400×2000 "
        "target, met before it (55.6 scans/s at main 4bfe382), missed. Since then "
        "(`_bearing_offsets`, fusionodom/estimators/doppler/radial.py) the per-row gradient "
        "scale is folded out of the sums and the sums run only over the nonzero bins of the "
        "denoised profiles (about 10 % of bins on the simulated logs and the real Boreas "
        "scan), in float64; the offsets equal the previous code's to within 5e-9 rad. "
        "Side by side with the previous code (round robin, 80 `scan_velocity` calls each "
        "cycling over the 16 scans of 4 s simulated `mixed` seed-0 logs, CPU medians, on this "
        "2-core machine while other jobs ran, load average 9–11): 400×2000 28.95 → 23.65 ms "
        "(34.5 → 42.3 scans/s; 1.22–1.28× over three such runs), 400×3600 66.4 → 51.4 ms "
        "(1.26–1.30×); the correction's share fell from 8.4 to 3.1 ms (400×2000) and from "
        "22.8 to 7.8 ms (400×3600) (`beam_width_deg=0` in the same runs: 20.6 and 43.6 ms). "
        "The rest of the stage, the zig-zag denoising and the pair correlation "
        "(fusionodom/radar/zigzag.py), was then made cheaper too (the Gaussian floor's "
        "transfer function cached, the odd FFT length at 3600 bins replaced by an exactly "
        "equivalent even one, the peak search on the lag window in NumPy; velocities equal "
        "to 1e-7 m/s): side by side with one torch thread 21.3 → 17.5 ms CPU per 400×2000 "
        "scan, which is what put the target above back to met (the table's figure is this "
        "run's). The correction's cost grows with the share of nonzero bins: with denoising "
        "that keeps most bins (`denoise.z_q=0`) the radial stage is slower than before "
        "(37 vs 29 ms CPU per 400×2000 scan). `beam_width_deg=0` turns it off.")
    add("- **Start-up**: `import fusionodom` imports no torch, GTSAM, filterpy, Gymnasium, "
        "timm, OpenCV or numpy; registry entries are `\"module:attribute\"` strings loaded "
        "on first use, and the command line imports only the chosen subcommand's module.")
    add("")
    add("GPU: this machine has none, so the matcher and learned estimators were not "
        "benchmarked on one.")
    add("")
    add("## Start-up")
    add("")
    add("`python benchmarks/bench_startup.py`: fresh interpreter each time (`python -m "
        "fusionodom ...`), process start included.")
    add("")
    add(_row("command", "s (wall) [IQR]", "CPU s", "heavy modules imported"))
    add(_row(*["---"] * 4))
    for name, t in startup.items():
        if "q1_s" not in t:
            continue
        add(_row(f"`{name}`", f"{t['median_s']:.3f} [{t['q1_s']:.3f}–{t['q3_s']:.3f}]",
                 f"{t['cpu_median_s']:.3f}", ", ".join(t["heavy_modules"]) or "none"))
    add(_row("`python -c pass` (for scale)", f"{startup['python -c pass']['median_s']:.3f}",
             "", ""))
    add("")
    add("## Memory over an hour")
    add("")
    if soak:
        last = max(soak["probes"].values(), key=lambda v: v["elapsed_s"], default=None)
        took = (f"it took {soak['wall_s'] / 60:.0f} min here" if "wall_s" in soak else
                f"still running when this page was written, {last['elapsed_s'] / 60:.0f} min in"
                if last else "just started")
        add(f"`{soak['command']}` (`make bench-soak`, run separately: {took}; machine "
            f"{soak['machine']['cpu']}, load {soak['machine']['load_average_1min']} at start). "
            f"{soak['scans']:,} scans of {soak['shape']} streamed through the default "
            f"pipeline from memory: {soak['segment_scans']} scans rendered once by the "
            "simulator's API and replayed with fresh copies and advancing timestamps "
            "(see the script's docstring).")
        add("")
        add(f"Measured at commit {soak.get('commit', 'not recorded')}"
            + ("" if "commit" in soak else
               " (the run of 2026-12-15 04:00 UTC, committed in 39dea16, before the de-skew "
               "defaults, the shared Doppler fit and the whole-image profiles of later "
               "commits)")
            + "; not rerun by `make bench` (it takes an hour): rerun `make bench-soak` "
            "after a change to what the pipeline keeps per scan.")
        add("")
        add(_row("after scans", "peak RSS MiB", "RSS now MiB", "elapsed s"))
        add(_row(*["---"] * 4))
        for k, v in soak["probes"].items():
            add(_row(f"{int(k):,}", f"{v['peak_rss_mib']:.0f}", f"{v['rss_mib']:.0f}",
                     f"{v['elapsed_s']:.0f}"))
        if "scans_per_s" in soak:
            add("")
            add(f"Whole soak: {soak['scans_per_s']:.1f} scans/s wall.")
    else:
        add("Not measured yet: `make bench-soak`.")
    add("")
    add("## Pose-graph fuser: cost per step over a long drive")
    add("")
    add("`python benchmarks/bench_pose_graph.py`: one `pose-graph` fuser (iSAM2 fixed lag) fed "
        f"{pg['steps']:,} synthetic steps; median over ±50 steps around each probe.")
    add("")
    add(_row("step", "ms/step wall [IQR]", "CPU ms/step", "RSS MiB"))
    add(_row(*["---"] * 4))
    for k, v in pg["probes"].items():
        add(_row(f"{int(k):,}", f"{v['median_ms']:.3f} [{v['q1_ms']:.3f}–{v['q3_ms']:.3f}]",
                 f"{v['cpu_median_ms']:.3f}",
                 f"{v['rss_mib']:.0f}" if v.get("rss_mib") else "—"))
    add("")
    learned = res.get("learned")
    if learned:
        add("## Learned estimators (mask G + DAVE-NN)")
        add("")
        add("`python benchmarks/bench_learned.py` on the 400×2000 log: `correlative` with the "
            "learned mask plus `dave` at the `cpu` profile on consecutive scans (each scan's "
            "network outputs computed once, as in a pipeline); the sensor makes 4 scans/s. "
            "Training throughput over a few optimiser steps, decoding included, validation "
            "excluded.")
        add("")
        add(_row("figure", "measured", "target"))
        add(_row("---", "---", "---"))
        for key, v in learned.items():
            if key.startswith("inference_cpu_profile_threads"):
                n = key.removeprefix("inference_cpu_profile_threads")
                add(_row(f"inference, cpu profile, {n} torch thread(s)",
                         f"{v['scans_per_s_median']:.2f} scans/s (median of {len(v['runs'])})",
                         "≥ 4 scans/s: " + ("yes" if v["scans_per_s_median"] >= 4 else "**no**")))
        for key, v in learned.get("training", {}).items():
            add(_row(f"training {key}, batch {v['batch']}",
                     f"{v['samples_per_s']:.2f} {v['unit']}/s", "—"))
        add("")
    add("## Profile of the end-to-end run (top functions by cumulative time)")
    add("")
    add("cProfile of one run over the first scans of the 400×3600 log, torch threads as "
        "above, read-ahead off (so decoding shows up in the profile).")
    add("")
    add("```")
    L.extend(e2e["profile"])
    add("```")
    add("")
    add("## Regression check")
    add("")
    add("Each figure's CPU time divided by the same run's reference workload (a fixed numpy "
        "FFT and matrix product), compared with the same ratio in `benchmarks/baseline.json`; "
        f"more than {THRESHOLD - 1:.0%} slower is flagged. Update the baseline with "
        "`python benchmarks/run_all.py --update-baseline` after an intended change.")
    add("")
    L.extend(f"- {line}" for line in reg)
    add("")
    PAGE.parent.mkdir(parents=True, exist_ok=True)
    tmp = PAGE.with_suffix(".md.tmp")
    tmp.write_text("\n".join(L) + "\n", encoding="utf-8")
    os.replace(tmp, PAGE)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--update-baseline", action="store_true",
                    help="write this run's figures to benchmarks/baseline.json")
    ap.add_argument("--with-legacy", action="store_true",
                    help="also run the older benchmarks (longer than 10 minutes)")
    ap.add_argument("--quick", action="store_true", help="a 30 s log and fewer repeats")
    ap.add_argument("--page-only", action="store_true",
                    help="rewrite docs/performance.md from the last run's bench_out/results "
                         "(e.g. after make bench-soak) without running anything")
    args = ap.parse_args()
    t0 = time.perf_counter()
    load0 = os.getloadavg()[0]
    started = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    res_dir = OUT / "results"
    res_dir.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(ROOT))
    if args.page_only:
        res = {k: json.loads((res_dir / f"{k}.json").read_text())
               for k in ("startup", "stages", "e2e", "pose_graph", "run")}
        if (res_dir / "learned.json").exists():
            res["learned"] = json.loads((res_dir / "learned.json").read_text())
        if SOAK.exists():
            res["soak"] = json.loads(SOAK.read_text())
        run_info = res.pop("run")
        # The run's own check (against the baseline it started with), not a comparison
        # with a baseline that run may have written itself.
        reg = run_info.get("regression")
        if reg is None:
            base = json.loads(BASELINE.read_text()) if BASELINE.exists() else None
            reg = regression(figures(res), base)
        write_page(res, reg, run_info["started"], run_info["wall_s"], tuple(run_info["load"]))
        print(f"rewrote {PAGE.relative_to(ROOT)} from {res_dir.relative_to(ROOT)}")
        return 0
    logs = simulate_logs(args.quick)
    rep = ["--repeats", "5" if args.quick else "10"]
    run("bench_startup.py", "--log", str(logs["3600"]), "--json", str(res_dir / "startup.json"))
    run("bench_stages.py", "--log", str(logs["3600"]), "--log-2000", str(logs["2000"]), *rep,
        "--json", str(res_dir / "stages.json"))
    run("bench_end_to_end.py", "--log", str(logs["3600"]), "--log-2000", str(logs["2000"]),
        "--prefix", "20" if args.quick else "30", "--rounds", "2",
        "--json", str(res_dir / "e2e.json"))
    run("bench_pose_graph.py", "--steps", "1100" if args.quick else "10100",
        "--probes", "100", "1000", *([] if args.quick else ["10000"]),
        "--json", str(res_dir / "pose_graph.json"))
    # The learned estimators (models of the profile's architecture; weights do not change
    # the speed): inference at the cpu profile, training throughput at both profiles.
    run("bench_learned.py", "--log", str(logs["2000"]), "--val-log", str(logs["2000"]),
        "--scans", "12" if args.quick else "24", "--steps", "2",
        "--json", str(res_dir / "learned.json"))
    res = {k: json.loads((res_dir / f"{k}.json").read_text())
           for k in ("startup", "stages", "e2e", "pose_graph")}
    if (res_dir / "learned.json").exists():
        res["learned"] = json.loads((res_dir / "learned.json").read_text())
    if SOAK.exists():
        res["soak"] = json.loads(SOAK.read_text())
    now = figures(res)
    base = json.loads(BASELINE.read_text()) if BASELINE.exists() else None
    reg = regression(now, base)
    print("\n=== regression check against benchmarks/baseline.json")
    print("\n".join(reg))
    if args.update_baseline:
        reg = [*reg, "this run wrote a new benchmarks/baseline.json (--update-baseline, after "
               "intended changes); the lines above compare with the previous one"
               + (f" (of {base['date']})" if base else "")]
        BASELINE.write_text(json.dumps({"date": started, "machine": res["stages"]["machine"],
                                        "figures": now}, indent=1) + "\n")
        print(f"wrote {BASELINE.relative_to(ROOT)}")
    failed = []
    if args.with_legacy:
        for title, cmd in LEGACY:
            print(f"\n=== {title}")
            try:
                run(*cmd)
            except subprocess.CalledProcessError:
                failed.append(cmd[0])
    wall_s, load = time.perf_counter() - t0, (load0, os.getloadavg()[0])
    (res_dir / "run.json").write_text(json.dumps({"started": started, "wall_s": wall_s,
                                                   "load": load, "regression": reg}))
    write_page(res, reg, started, wall_s, load)
    print(f"\nwrote {PAGE.relative_to(ROOT)} ({(time.perf_counter() - t0) / 60:.1f} min)")
    if failed:
        print(f"failed: {', '.join(failed)}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
