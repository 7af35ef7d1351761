"""``results.md`` and ``results.json``: the table, the paper's numbers, the findings.

The paper's numbers are Table II of Rennie et al. on the *real* RDD; the rows here are
measured on whatever logs the benchmark ran on (simulated unless ``--logs-test``), so
the two columns are labelled apart and never mixed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fusionodom.benchmark.aggregate import Stat, TableRow
from fusionodom.benchmark.store import write_atomic, write_json_atomic

__all__ = ["markdown_table", "findings", "sensor_notes", "write_results"]


def _fmt(s: Stat, digits: int) -> str:
    if s.mean is None:
        return "n/a"
    if s.std is None:
        return f"{s.mean:.{digits}f}"
    return f"{s.mean:.{digits}f} ± {s.std:.{digits}f}"


def markdown_table(rows: Sequence[TableRow], paper: bool = True) -> str:
    """The table as Markdown: mean ± std over seeds, and the paper's RDD numbers."""
    head = "| row | what | trans. err % | rot. err °/km | catastrophic | frames |"
    sep = "|---|---|---:|---:|---:|---:|"
    if paper:
        head += " paper, real RDD: trans. % | paper, real RDD: rot. °/km |"
        sep += "---:|---:|"
    lines = [head, sep]
    for r in rows:
        st = r.stats
        line = (
            f"| `{r.name}` | {r.description} | {_fmt(st['translation_error_pct'], 2)} | "
            f"{_fmt(st['rotation_error_deg_per_km'], 2)} | "
            f"{_fmt(st['catastrophic_frames'], 1)} | {_fmt(st['frames'], 0)} |"
        )
        if paper:
            line += (
                " — | — |" if r.paper is None else f" {r.paper[0]:.2f} | {r.paper[1]:.2f} |"
            )
        lines.append(line)
    return "\n".join(lines)


def sensor_notes(rows: Sequence[TableRow]) -> list[str]:
    """One sentence per sensor variant: which rows ran on which logs (Markdown)."""
    by_variant: dict[str, tuple[str, list[str]]] = {}
    for r in rows:
        if r.sensor is not None:
            by_variant.setdefault(r.sensor["name"], (r.sensor["description"], []))[1].append(
                f"`{r.name}`"
            )
    return [
        f"Rows {', '.join(names)} are trained and scored on {desc}; the other rows on the "
        "benchmark's own (modulated) logs. Paired: the same worlds and drives, scored per "
        "seed on the same routes."
        for desc, names in by_variant.values()
    ]


def _get(rows: Sequence[TableRow], name: str) -> TableRow | None:
    return next((r for r in rows if r.name == name), None)


def _mean(r: TableRow | None, key: str) -> float | None:
    return None if r is None else r.stats[key].mean


def findings(overall: Sequence[TableRow], by_route: Mapping[str, Sequence[TableRow]]) -> list[str]:
    """The paper's findings checked one by one against the measured rows (Markdown)."""
    out: list[str] = []
    tp = "translation_error_pct"
    m2 = _get(overall, "2-channel-doppler")
    for other in ("raw", "no-doppler-200"):
        a, b = _mean(m2, tp), _mean(_get(overall, other), tp)
        if a is None or b is None:
            out.append(f"- *Does `2-channel-doppler` beat `{other}`?* Not measured (a row is "
                       "missing).")
            continue
        verdict = "Yes" if a < b else "**No**: the paper's finding does not reproduce here"
        out.append(f"- *Does `2-channel-doppler` beat `{other}`?* {verdict} "
                   f"({a:.2f} % vs {b:.2f} %, mean over seeds).")
    fused = _get(overall, "fused")
    if fused is not None and fused.stats["catastrophic_frames"].mean is not None:
        vals = [v for v in fused.stats["catastrophic_frames"].values if v is not None]
        ok = all(v == 0 for v in vals)
        raw_c = _mean(_get(overall, "raw"), "catastrophic_frames")
        m2_c = _mean(m2, "catastrophic_frames")
        out.append(
            "- *Does `fused` remove every catastrophic frame?* "
            + ("Yes" if ok else "**No**")
            + f" (per seed: {', '.join(str(int(v)) for v in vals)}; `raw` "
            + (f"{raw_c:.1f}" if raw_c is not None else "n/a")
            + ", `2-channel-doppler` "
            + (f"{m2_c:.1f}" if m2_c is not None else "n/a")
            + " on average)."
        )
    else:
        out.append("- *Does `fused` remove every catastrophic frame?* Not measured.")
    rich = by_route.get("campus")
    if rich:
        a, b = _mean(_get(rich, "fused"), tp), _mean(_get(rich, "2-channel-doppler"), tp)
        if a is not None and b is not None:
            if a <= b:
                verdict = "**No**: here `fused` is not worse than the mask alone"
            elif a <= 1.5 * b:
                verdict = "Yes, slightly, as the paper observed"
            else:
                verdict = (
                    f"It is worse, but not slightly ({a / b:.1f}× the mask's error; the "
                    "paper saw a small loss)"
                )
            out.append(
                "- *Is `fused` slightly worse than the mask alone on feature-rich logs "
                f"(campus)?* {verdict} ({a:.2f} % vs {b:.2f} %)."
            )
        else:
            out.append("- *`fused` vs the mask alone on feature-rich logs:* not measured.")
    else:
        out.append("- *`fused` vs the mask alone on feature-rich logs:* no campus test log.")
    return out


def _adopted(meta: Mapping[str, Any]) -> str:
    n = meta.get("adopted", 0)
    return (
        f", {n} of them evaluate tasks taken from finished tasks that scored the same rows "
        "on the same inputs among others" if n else ""
    )


def write_results(
    out: Path,
    *,
    overall: Sequence[TableRow],
    by_route: Mapping[str, Sequence[TableRow]],
    meta: Mapping[str, Any],
    figures: Sequence[Path],
    warnings: Sequence[str] = (),
) -> tuple[Path, Path]:
    """Write ``out/results.md`` and ``out/results.json`` (each atomically).

    ``warnings``: ``WARNING:`` lines about degraded runs behind the numbers.
    """
    data = {
        **meta,
        "degraded": bool(warnings),
        "warnings": list(warnings),
        "rows": [r.to_dict() for r in overall],
        "by_route": {k: [r.to_dict() for r in v] for k, v in by_route.items()},
        "findings": findings(overall, by_route),
        "sensor_notes": sensor_notes(overall),
        "figures": [str(p.relative_to(out)) for p in figures],
    }
    j = write_json_atomic(out / "results.json", data)
    cfg = meta.get("config", {})
    lines = [
        "# Benchmark results",
        "",
        f"Command: `{meta.get('command', '')}`",
        "",
        f"Machine: {meta.get('machine', '')}. Wall clock of this invocation: "
        f"{meta.get('wall_s', 0.0) / 60:.1f} min ({meta.get('executed', 0)} tasks run, "
        f"{meta.get('reused', 0)} reused from earlier runs{_adopted(meta)}; backend "
        f"{meta.get('backend', '')}).",
        "",
        f"Profile `{cfg.get('profile')}`, {cfg.get('seeds')} seeds, logs: "
        f"{meta.get('logs', '')}. Training budget per model and seed: "
        f"{meta.get('budget', '')}.",
        "",
        "Each cell: mean ± sample std over seeds of the metric pooled over a seed's test "
        "logs (KITTI errors averaged over all segments of all logs; catastrophic frames: "
        "|t_x error| > 1 m, summed). The last two columns are the paper's Table II on the "
        "**real RDD**, for context: not the same data.",
        "",
        markdown_table(overall),
        "",
    ]
    notes = sensor_notes(overall)
    if notes:
        lines += [*notes, ""]
    if meta.get("plan_warnings"):
        lines += [*meta["plan_warnings"], ""]
    if warnings:
        lines += ["Numbers resting on degraded runs:", "", *[f"- {w}" for w in warnings], ""]
    for route, rows in by_route.items():
        lines += [f"## Test logs of route `{route}`", "", markdown_table(rows, paper=False), ""]
    lines += ["## The paper's findings, checked", "", *data["findings"], ""]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"![{p.stem}]({p.relative_to(out)})" for p in figures]
        lines.append("")
    m = write_atomic(out / "results.md", "\n".join(lines))
    return m, j
