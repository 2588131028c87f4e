"""The output of `fss-sat bench --speed` (`fss_sat.evaluation.speed`): the markdown tables and
the cost-curve plot, from the rows `run_speed` returns."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fss_sat.errors import InputError

SAMPLERS: tuple[str, ...] = ("greedy", "maxsat", "compiled")  # the samplers measured, in the order they run


def _num(v: Any, fmt: str) -> str:
    return "-" if v is None else format(v, fmt)


def _ms(v: float | None) -> str:
    return "-" if v is None else (f"{v:.3f}" if v < 1 else f"{v:.3g}" if v < 100 else f"{v:.0f}")


def speed_table(rows: list[dict[str, Any]], seconds: float | None = None) -> str:
    """The table rows as markdown (ratios to greedy, caps), a note per fallback, error or MaxSAT
    route, the cost curve as a second table, then the wall time when given."""
    head = ("task", "features", "sampler", "fit s", "per-frame ms", "batch ms/frame", "ratio per frame", "ratio batch",
            "marginals frames/s", "first/warm (map, marginals)", "objective mismatches", "meets cap")
    lines = ["| " + " | ".join(head) + " |", "|---|---:|---|" + "---:|" * 8 + "---|"]
    notes: list[str] = []
    for r in (r for r in rows if r["part"] == "table"):
        fw = "-"
        if r["first_warm_map"] is not None or r["first_warm_marginals"] is not None:
            fw = f"{_num(r['first_warm_map'], '.2f')}, {_num(r['first_warm_marginals'], '.2f')}"
        mm = "-" if r["mismatches"] is None else f"{r['mismatches']} of {r['frames_checked']}"
        cap = r["meets_cap"] + (f" ({r['cap_detail']})" if r["cap_detail"] else "")
        sampler = r["sampler"] + (" (fallback)" if r["fallback"] else "") + (" (error)" if r["error"] else "")
        cells = [r["task"], str(r["features"]), sampler, _num(r["fit_s"], ".2f"), _ms(r["per_frame_ms"]),
                 _ms(r["batch_ms_per_frame"]), _num(r["ratio_per_frame"], ".1f"), _num(r["ratio_batch"], ".1f"),
                 _num(r["marginals_frames_per_s"], ",.0f"), fw, mm, cap]
        lines.append("| " + " | ".join(cells) + " |")
        what = f"{r['task']} {r['sampler']}"
        if r["error"]:
            notes.append(f"{what}: {r['error']}")
        if r["note"]:
            notes.append(f"{what}: {r['note']}")
        if r["sampler"] == "maxsat" and r["fast_path"] is not None:
            solver = max(0.0, 1.0 - r["fast_path"] - (r["by_circuit"] or 0.0) - (r.get("by_matching") or 0.0))
            notes.append(f"{what}: frames by the fast path {r['fast_path']:.0%}, the matching tier "
                         f"{r.get('by_matching') or 0.0:.0%}, the circuit {r['by_circuit'] or 0.0:.0%}, "
                         f"the solver {solver:.0%}; timeouts {r['timeouts']}")
        if r["sampler"] == "compiled" and not r.get("fallback") and r.get("by_matching") is not None:
            notes.append(f"{what}: frames by the matching relaxation {r['by_matching']:.0%}, "
                         f"the circuit {r['by_circuit'] or 0.0:.0%}")
        if r["marginals_frames"] is not None and r["marginals_frames"] < r["batch"]:
            notes.append(f"{what}: marginals on batches of {r['marginals_frames']} frames (the budget)")
        if r["invalid"]:
            notes.append(f"{what}: {r['invalid']} batch answers violate the hard constraints")
    out = "\n".join(lines) + "\n"
    if notes:
        out += "\n" + "\n".join(notes) + "\n"
    curve = [r for r in rows if r["part"] == "curve"]
    if curve:
        out += "\n| cost curve | features | greedy ms/frame | maxsat ms/frame | compiled ms/frame | mismatches |\n"
        out += "|---|---:|---:|---:|---:|---:|\n"
        for spec in dict.fromkeys(r["spec"] for r in curve):
            by = {r["sampler"]: r for r in curve if r["spec"] == spec}
            c = by.get("compiled", {})
            comp = _ms(c.get("per_frame_ms")) + (" (fallback)" if c.get("fallback") else "")
            m = by.get("maxsat", {}).get("mismatches")
            first = next(iter(by.values()))
            out += (f"| {first['task']} | {first['features']} | {_ms(by.get('greedy', {}).get('per_frame_ms'))} | "
                    f"{_ms(by.get('maxsat', {}).get('per_frame_ms'))} | {comp} | {'-' if m is None else m} |\n")
    if seconds is not None:
        out += f"\ntotal {seconds:.1f} s\n"
    return out


def plot_speed(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """The cost curve: median time per frame (log y) against features, one panel per domain of
    the curve rows, a line per sampler (hollow markers: compiled fell back). Returns the path."""
    try:
        import matplotlib
    except ImportError:  # pragma: no cover - optional extra
        raise InputError("--plots needs matplotlib: pip install 'fss_sat[plot]'") from None

    curve = [r for r in rows if r["part"] == "curve" and r["per_frame_ms"] is not None]
    if not curve:
        raise InputError("speed bench: no cost-curve rows to plot")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    domains = list(dict.fromkeys(r["domain"] for r in curve))
    fig, axes = plt.subplots(1, len(domains), figsize=(5.5 * len(domains), 4.5), squeeze=False)
    styles = {"greedy": ("o", "-"), "maxsat": ("s", "--"), "compiled": ("^", "-.")}
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, dom in zip(axes[0], domains):
        for k, name in enumerate(SAMPLERS):
            pts = sorted((r for r in curve if r["domain"] == dom and r["sampler"] == name), key=lambda r: r["features"])
            if not pts:
                continue
            marker, line = styles[name]
            xs, ys = [r["features"] for r in pts], [r["per_frame_ms"] for r in pts]
            ax.plot(xs, ys, line, marker=marker, color=colours[k % len(colours)], label=name,
                    markevery=[i for i, r in enumerate(pts) if not r["fallback"]])
            fell = [r for r in pts if r["fallback"]]
            if fell:
                ax.plot([r["features"] for r in fell], [r["per_frame_ms"] for r in fell], marker, mfc="none",
                        color=colours[k % len(colours)], label=f"{name}: fell back to MaxSAT")
        ax.set_yscale("log")
        ax.set_xlabel("features")
        ax.set_ylabel("ms per frame (median, one frame per call)")
        ax.set_title(f"{'gripper (IPC, untyped)' if dom == 'gripper-ipc' else dom}: time per frame")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
