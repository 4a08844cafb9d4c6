"""A campaign's report, regenerated from its Parquet episode table alone: `report.md` and plots.

Per approach: the cycle-time distribution (mean, std, 95 % t interval, a histogram), the reduction
against the laser scanner and against no safety (Welch's interval of the difference in seconds, a
bootstrap interval of the relative reduction), the judge's violations with the exact one-sided 95 %
upper bound on the per-episode violation probability (Clopper-Pearson: zero in N gives
1 - 0.05^(1/N), about 3/N), the smallest judge margin and true separation, and the share of time
at full speed per phase of the worker; then the worst episodes by margin with the command that
reruns each, the failed episodes with their errors, and, for a sweep, the map of the cycle-time
saving against the scanner over the swept fields.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from hrsf_drake.campaign_stats import clopper_pearson_upper, mean_ci, reduction_ci, welch_difference
from hrsf_drake.campaign_table import read_rows
from hrsf_drake.human_motion import PHASES

SCANNER, NONE = "laser_scanner", "no_safety"
WORST = 10


def _ok(rows):
    return [r for r in rows if r["error"] is None]


def _cycles(rows) -> list[float]:
    return [r["cycle_time_s"] for r in _ok(rows)
            if r["cycle_time_s"] is not None and math.isfinite(r["cycle_time_s"])]


def _fmt(value, fmt=".3f") -> str:
    return "—" if value is None or not math.isfinite(value) else f"{value:{fmt}}"


def approach_summary(rows: list[dict]) -> dict[str, dict]:
    """Per approach (in order of first appearance): the report's numbers."""
    by = defaultdict(list)
    for r in rows:
        by[r["approach"]].append(r)
    result = {}
    for approach, mine in by.items():
        ok = _ok(mine)
        cycles = _cycles(mine)
        flagged = sum(1 for r in ok if (r["judge_violations"] or 0) > 0)
        margins = [r["judge_min_margin_m"] for r in ok if r["judge_min_margin_m"] is not None]
        separations = [r["min_true_separation_m"] for r in ok
                       if r["min_true_separation_m"] is not None]
        shares = {}
        for phase in PHASES:
            values = [r[f"full_speed_share_{phase}"] for r in ok
                      if r[f"full_speed_share_{phase}"] is not None
                      and math.isfinite(r[f"full_speed_share_{phase}"])]
            shares[phase] = float(np.mean(values)) if values else math.nan
        result[approach] = {
            "episodes": len(ok), "failed": len(mine) - len(ok), "cycles": cycles,
            "cycle": mean_ci(cycles), "std": float(np.std(cycles, ddof=1)) if len(cycles) > 1
            else math.nan, "violations": sum(r["judge_violations"] or 0 for r in ok),
            "episodes_flagged": flagged,
            "p_violation_upper": clopper_pearson_upper(flagged, len(ok)) if ok else math.nan,
            "pfl": sum(r["judge_pfl_violations"] or 0 for r in ok),
            "skull": sum(r["judge_skull_contacts"] or 0 for r in ok),
            "min_margin_m": min(margins) if margins else math.nan,
            "min_true_separation_m": min(separations) if separations else math.nan,
            "full_speed_share": shares}
    for approach, s in result.items():
        for ref in (SCANNER, NONE):
            if ref in result and ref != approach:
                s[f"vs_{ref}"] = reduction_ci(s["cycles"], result[ref]["cycles"])
                s[f"diff_{ref}"] = welch_difference(result[ref]["cycles"], s["cycles"])
    return result


def main_table(summary: dict[str, dict]) -> str:
    lines = ["| approach | episodes (failed) | cycles | cycle time mean ± std [95 % CI] (s) | "
             "vs laser scanner | vs no safety | judge violations (episodes) | "
             "p_violation 95 % upper | PFL / skull | min margin (m) | min true separation (m) | "
             "full speed " + " / ".join(PHASES) + " |", "|" + "---|" * 12]
    for approach, s in summary.items():
        c = s["cycle"]
        cycle = "—" if not math.isfinite(c.value) else (
            f"{c.value:.2f} ± {_fmt(s['std'], '.2f')} [{_fmt(c.low, '.2f')}, {_fmt(c.high, '.2f')}]")

        def vs(ref):
            if f"vs_{ref}" not in s:
                return "—"
            d = s[f"diff_{ref}"]
            return (f"{s[f'vs_{ref}'].text('+.1f', 100, ' %')} ({d.text('+.2f')} s)"
                    if math.isfinite(d.value) else "—")
        shares = " / ".join(_fmt(100 * s["full_speed_share"][p], ".0f") for p in PHASES)
        lines.append(
            f"| {approach} | {s['episodes']} ({s['failed']}) | {len(s['cycles'])} | {cycle} | "
            f"{vs(SCANNER)} | {vs(NONE)} | {s['violations']} ({s['episodes_flagged']}) | "
            f"{_fmt(s['p_violation_upper'], '.4f')} | {s['pfl']} / {s['skull']} | "
            f"{_fmt(s['min_margin_m'])} | {_fmt(s['min_true_separation_m'])} | {shares} % |")
    return "\n".join(lines)


def worst_table(rows: list[dict], count: int = WORST) -> str:
    judged = sorted((r for r in _ok(rows) if r["judge_min_margin_m"] is not None),
                    key=lambda r: r["judge_min_margin_m"])[:count]
    lines = ["| margin (m) | region | violations | approach | member | seed | variant | rerun |",
             "|---|---|---|---|---|---|---|---|"]
    for r in judged:
        lines.append(f"| {r['judge_min_margin_m']:.3f} | {r['judge_min_margin_region']} | "
                     f"{r['judge_violations']} | {r['approach']} | {r['member']} | {r['seed']} | "
                     f"{r['variant'] or '—'} | `{r['rerun']}` |")
    return "\n".join(lines)


def sweep_values(rows: list[dict]) -> dict[str, list]:
    """The swept fields and their values (in order of appearance)."""
    fields: dict[str, list] = {}
    for r in rows:
        for field, value in json.loads(r["sweep"] or "{}").items():
            fields.setdefault(field, [])
            if value not in fields[field]:
                fields[field].append(value)
    return fields


def sweep_savings(rows: list[dict]) -> dict[str, dict[str, float]]:
    """Per approach (not the scanner), per sweep point (its JSON), the relative cycle-time saving
    against the laser scanner at that point."""
    by = defaultdict(list)
    for r in rows:
        by[(r["sweep"], r["approach"])].append(r)
    result: dict[str, dict[str, float]] = defaultdict(dict)
    for (point, approach), mine in by.items():
        reference = _cycles(by.get((point, SCANNER), []))
        if approach == SCANNER or not reference:
            continue
        result[approach][point] = reduction_ci(_cycles(mine), reference).value
    return dict(result)


def _label(value) -> str:
    return json.dumps(value) if isinstance(value, (list, dict)) else f"{value:g}" if isinstance(
        value, (int, float)) else str(value)


def plot_sweep(rows: list[dict], path: Path) -> Path | None:
    """The saving against the scanner over each swept field (lines per approach; a heatmap per
    approach for two fields)."""
    fields = sweep_values(rows)
    savings = sweep_savings(rows)
    if not fields or not savings:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(fields)
    if len(names) == 2:
        fig, axes = plt.subplots(1, len(savings), figsize=(4.5 * len(savings), 3.8), squeeze=False)
        a, b = names
        # One colour scale for every panel, centred on zero: green saves time, red costs it.
        extent = max([100 * abs(v) for points in savings.values() for v in points.values()
                      if np.isfinite(v)] or [1.0])
        for ax, (approach, points) in zip(axes[0], savings.items()):
            grid = np.full((len(fields[b]), len(fields[a])), np.nan)
            for point, value in points.items():
                p = json.loads(point)
                grid[fields[b].index(p[b]), fields[a].index(p[a])] = 100 * value
            image = ax.imshow(grid, origin="lower", cmap="RdYlGn", aspect="auto",
                              vmin=-extent, vmax=extent)
            for (i, j), v in np.ndenumerate(grid):
                ax.text(j, i, _fmt(v, ".0f"), ha="center", va="center", fontsize=8)
            ax.set_xticks(range(len(fields[a])), [_label(v) for v in fields[a]], fontsize=7)
            ax.set_yticks(range(len(fields[b])), [_label(v) for v in fields[b]], fontsize=7)
            ax.set(xlabel=a, ylabel=b, title=approach.removeprefix("oracle_"))
            fig.colorbar(image, ax=ax, label="saving vs laser scanner [%]")
    else:
        fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 3.8), squeeze=False)
        for ax, field in zip(axes[0], names):
            for approach, points in savings.items():
                xs, ys = [], []
                for k, value in enumerate(fields[field]):
                    got = [v for point, v in points.items() if json.loads(point)[field] == value]
                    xs.append(k)
                    ys.append(100 * float(np.nanmean(got)) if got else np.nan)
                ax.plot(xs, ys, marker="o", label=approach.removeprefix("oracle_"))
            ax.set_xticks(range(len(fields[field])), [_label(v) for v in fields[field]], fontsize=7)
            ax.set(xlabel=field, ylabel="cycle-time saving vs laser scanner [%]")
            ax.grid(True, ls="--", alpha=0.4)
            ax.legend(fontsize=7)
    fig.suptitle("Where body-part awareness pays")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def plot_histograms(summary: dict[str, dict], path: Path) -> Path | None:
    with_cycles = {a: s["cycles"] for a, s in summary.items() if s["cycles"]}
    if not with_cycles:
        return None
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    everything = np.concatenate([np.asarray(c) for c in with_cycles.values()])
    bins = np.linspace(everything.min() - 0.05, everything.max() + 0.05, 25)
    fig, axes = plt.subplots(len(with_cycles), 1, figsize=(7, 1.7 * len(with_cycles)),
                             sharex=True, squeeze=False)
    for ax, (approach, cycles) in zip(axes[:, 0], with_cycles.items()):
        ax.hist(cycles, bins=bins, color="tab:blue", alpha=0.8)
        ax.axvline(np.mean(cycles), color="k", ls="--", lw=1)
        ax.set_ylabel("episodes", fontsize=7)
        ax.set_title(f"{approach} (n = {len(cycles)})", fontsize=8)
    axes[-1, 0].set_xlabel("cycle time [s]")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write_report(directory: str | Path, name: str = "") -> Path:
    """Reads `<directory>/episodes/` and writes `<directory>/report.md` and its plots."""
    directory = Path(directory)
    rows = read_rows(directory)
    summary = approach_summary(rows)
    failed = [r for r in rows if r["error"] is not None]
    lines = [f"# Campaign {name or directory.name}", "",
             f"{len(rows)} episodes in `{directory / 'episodes'}` ({len(failed)} failed), "
             f"{sum(r['simulated_time_s'] or 0 for r in rows):.0f} s simulated, "
             f"{sum((r['wall_time_s'] or 0) + (r['replay_time_s'] or 0) for r in rows):.0f} s of "
             f"worker time (loops and their truth replays). Regenerate with "
             f"`python sims/campaign.py --report_only --out {directory.parent} --name "
             f"{name or directory.name}`.", "", main_table(summary), "",
             "Cycle times of the episodes whose robot returned home (an adversarial episode ends "
             "at its cap, by design: it counts for safety, not for cycle time). vs: the relative "
             "cycle-time reduction [bootstrap 95 % CI] (the difference of means, Welch 95 % CI). "
             "p_violation: the exact one-sided 95 % upper bound on the share of episodes with a "
             "judge violation (Clopper-Pearson). Full speed: the share of the samples with the "
             "speed cap at full speed, per phase of the worker.", ""]
    files = [plot_histograms(summary, directory / "plots" / "cycle_times.png"),
             plot_sweep(rows, directory / "plots" / "sweep.png")]
    if files[0]:
        lines += ["![cycle times](plots/cycle_times.png)", ""]
    lines += ["## Worst episodes by judge margin", "", worst_table(rows), ""]
    if failed:
        lines += ["## Failed episodes", "", "| key | error |", "|---|---|"]
        lines += [f"| {r['key']} | {(r['error'] or '').splitlines()[0][:200]} |" for r in failed[:50]]
        lines.append("")
    fields = sweep_values(rows)
    if fields:
        lines += ["## Sweep: cycle-time saving against the laser scanner", "",
                  "| approach | " + " | ".join(fields) + " | saving |",
                  "|---|" + "---|" * (len(fields) + 1)]
        for approach, points in sweep_savings(rows).items():
            for point, value in points.items():
                p = json.loads(point)
                lines.append(f"| {approach} | " + " | ".join(_label(p[f]) for f in fields)
                             + f" | {_fmt(100 * value, '+.1f')} % |")
        if files[1]:
            lines += ["", "![sweep](plots/sweep.png)"]
        lines.append("")
    path = directory / "report.md"
    path.write_text("\n".join(lines))
    return path
