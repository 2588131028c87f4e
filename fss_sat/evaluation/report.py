"""The benchmark's output: the markdown table with its per-problem notes, and the PNG plots.

`markdown_table` is what `fss-sat bench` prints; `write_plots` draws the precision-recall
curves per (problem, estimator), with the AUC in the legend (the seed paper's Figure 3a/b),
and the validity bars per problem (3c/d). matplotlib loads only when plotting.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from fss_sat.errors import InputError
from fss_sat.evaluation.bench import ROW_KEYS, BenchReport, BenchResult


def _fmt(v: Any, digits: int = 3) -> str:
    if isinstance(v, float):
        return "nan" if math.isnan(v) else f"{v:.{digits}f}"
    return str(v)


PLAN_KEYS = ("plan_found", "plan_success", "plan_timeouts")


def markdown_table(report: BenchReport) -> str:
    """The rows as a markdown table (the JSON keys plus frames per second), then one note line per problem.

    The plan columns appear only when the run scored plan success.
    """
    planned = any(r.plan_timeouts is not None for r in report.rows)
    keys = [k for k in ROW_KEYS if planned or k not in PLAN_KEYS]
    head = "| " + " | ".join(keys) + " | frames_per_s |"
    align = "|" + "|".join("---" if k in ("domain", "problem", "estimator", "sampler") else "---:" for k in keys) + "|---:|"
    lines = [head, align]
    for res in report.results:
        r = res.row
        cells = [_fmt(getattr(r, k), 2 if k.startswith("ms_") else 3) for k in keys]
        lines.append("| " + " | ".join(cells) + f" | {res.frames_per_s:.0f} |")
    lines.append("")
    for n in report.notes:
        states = f"{n.n_states} reachable states" if n.n_states is not None else "not enumerated"
        judged = "BFS reachability" if n.validity_kind == "reachable" else "the complete constraint set"
        extra = f"; skipped {', '.join(n.skipped)} (not enumerable)" if n.skipped else ""
        if n.n_states is None:
            extra += "; maxsat scores are perturb-and-MAP estimates of the marginals"
        lines.append(
            f"{n.name}: {n.n_features} features, {states}; {n.n_dead} dead atoms excluded from AUC/hamming; "
            f"validity judged by {judged}; ll_gap optimum from {n.ll_source}; "
            f"{n.fraction_false:.1%} of test labels false{extra}"
        )
    lines.append(f"total {report.seconds:.1f} s")
    return "\n".join(lines) + "\n"


def write_plots(report: BenchReport, out_dir: str | Path) -> list[Path]:
    """PR curves per (problem, estimator) with AUC in the legend, validity bars per problem."""
    import numpy as np

    try:
        import matplotlib
    except ImportError:  # pragma: no cover - optional extra
        raise InputError("--plots needs matplotlib: pip install 'fss_sat[plot]'") from None

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fss_sat.evaluation.metrics import pr_curve

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    groups: dict[tuple[str, str, str], list[BenchResult]] = {}
    for r in report.results:
        groups.setdefault((r.row.domain, r.row.problem, r.row.estimator), []).append(r)
    for (dom, prob, est), rs in groups.items():
        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        for k, r in enumerate(rs):  # dashes keep coinciding curves (maxsat = exact) visible
            rec, prec = pr_curve(r.labels, r.scores)
            style = ("-", "--", "-.", ":")[k % 4]
            ax.plot(rec, prec, style, drawstyle="steps-post", label=f"{r.row.sampler} (AUC {_fmt(r.row.micro_pr_auc)})")
        ax.set_xlabel("recall")
        ax.set_ylabel("precision")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1.02)
        ax.set_title(f"{dom}/{prob}, {est}: micro-averaged precision-recall")
        ax.legend(loc="lower left", fontsize=8)
        fig.tight_layout()
        path = out / f"pr_{dom}_{prob}_{est}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    by_problem: dict[tuple[str, str], list[BenchResult]] = {}
    for r in report.results:
        by_problem.setdefault((r.row.domain, r.row.problem), []).append(r)
    for (dom, prob), rs in by_problem.items():
        ests = list(dict.fromkeys(r.row.estimator for r in rs))
        samps = list(dict.fromkeys(r.row.sampler for r in rs))
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        width = 0.8 / max(1, len(samps))
        for ax, key, title in ((axes[0], "validity", "validity at the threshold"), (axes[1], "validity_auc", "validity AUC (t = 0.05..0.95)")):
            for j, s in enumerate(samps):
                vals = [next((getattr(r.row, key) for r in rs if r.row.estimator == e and r.row.sampler == s), 0.0) for e in ests]
                ax.bar(np.arange(len(ests)) + j * width - 0.4 + width / 2, vals, width, label=s)
            ax.set_xticks(np.arange(len(ests)))
            ax.set_xticklabels(ests)
            ax.set_ylim(0, 1.05)
            ax.set_title(title)
        axes[0].set_ylabel("fraction of valid states")
        axes[1].legend(fontsize=8)
        fig.suptitle(f"{dom}/{prob}: state validity")
        fig.tight_layout()
        path = out / f"validity_{dom}_{prob}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written
