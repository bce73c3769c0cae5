"""Work-precision reports: a Markdown table, the fastest setting per error level, a log–log plot
(error against wall time, one line per setting) and plain JSON."""

from __future__ import annotations

import math
from pathlib import Path

from icada.bench.runner import Sample

__all__ = ["LEVELS", "fastest", "plot", "recommend", "to_json", "to_markdown"]

#: Relative error levels of the "fastest setting" table.
LEVELS = (1e-2, 1e-3, 1e-4, 1e-5, 1e-6)


def _ok(samples) -> list[Sample]:
    return [s for s in samples if s.success and not math.isnan(s.error)]


def fastest(samples, level: float) -> Sample | None:
    """The quickest successful sample whose error is at most ``level`` (None: none reaches it)."""
    good = [s for s in _ok(samples) if s.error <= level]
    return min(good, key=lambda s: s.time) if good else None


def recommend(result: dict) -> Sample | None:
    """Recommended default: the fastest setting reaching the ladder's target error, else the most
    accurate one."""
    best = fastest(result["samples"], result["target"])
    if best is None and _ok(result["samples"]):
        best = min(_ok(result["samples"]), key=lambda s: s.error)
    return best


def _name(s: Sample) -> str:
    return f"{s.setting.line} {s.setting.label}"


def _fmt_err(s: Sample) -> str:
    return "—" if math.isnan(s.error) else f"{s.error:.2e}"


def _ladder_lines(info: dict | None) -> list[str]:
    """One line on the ladder: why these rungs, which axes, the benchmark horizon."""
    if not info:
        return []
    text = f"Ladder ({', '.join(info['axes'])})"
    if info.get("t_end") is not None:
        text += f", first {info['t_end']:g} s"
    if info.get("rationale"):
        text += f": {info['rationale']}"
    return [text + ". Settings giving the same scene as an earlier row reuse its run.", ""]


def to_markdown(result: dict, plot_name: str | None = None) -> str:
    """The report of one scene as Markdown (table of every sample, fastest per error level)."""
    ref = result["reference"]
    out = [
        f"## {result['scene']}",
        "",
        result["description"],
        "",
        f"Reference ({ref['kind']}): {ref['description']}; error = max ‖probe {ref['probe']} − "
        f"reference‖ / {ref['scale']:.4g}.",
        "",
        *_ladder_lines(result.get("ladder")),
        "| line | setting | DOF | error | time [s] | steps | nfev | outcome |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for s in result["samples"]:
        outcome = "ok" if s.success else s.message.replace("|", "/")
        c = s.counters
        out.append(
            f"| {s.setting.line} | {s.setting.label} | {s.n_dof} | {_fmt_err(s)} | "
            f"{s.time:.3g} | {c.get('steps', '')} | {c.get('nfev', '')} | {outcome} |"
        )
    out += ["", "| error ≤ | fastest setting | time [s] | error |", "|---:|---|---:|---:|"]
    for level in LEVELS:
        s = fastest(result["samples"], level)
        out.append(
            f"| {level:g} | "
            + ("not reached | | |" if s is None else f"{_name(s)} | {s.time:.3g} | {_fmt_err(s)} |")
        )
    best = recommend(result)
    out += [
        "",
        f"Recommended default (target error {result['target']:g}): "
        + (
            "none (every run failed)"
            if best is None
            else f"**{_name(best)}** ({best.time:.3g} s, error {_fmt_err(best)})"
        ),
    ]
    if plot_name:
        out += ["", f"![work-precision {result['scene']}]({plot_name})"]
    return "\n".join(out) + "\n"


def to_json(result: dict) -> dict:
    """Plain-JSON version of a :func:`~icada.bench.runner.run_bench` result."""
    best = recommend(result)
    return {
        **{k: v for k, v in result.items() if k != "samples"},
        "samples": [s.to_json() for s in result["samples"]],
        "fastest": {
            f"{lv:g}": (None if (s := fastest(result["samples"], lv)) is None else _name(s))
            for lv in LEVELS
        },
        "recommended": None if best is None else _name(best),
    }


def plot(result: dict, path: str | Path) -> Path:
    """Write the work-precision plot (log–log error against time, one line per setting) as PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lines: dict[str, list[Sample]] = {}
    for s in _ok(result["samples"]):
        if s.error > 0:
            lines.setdefault(s.setting.line, []).append(s)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for name, ss in lines.items():
        ax.loglog([s.time for s in ss], [s.error for s in ss], "o-", label=name)
    ax.axhline(result["target"], color="grey", lw=0.8, ls="--")
    ax.set_xlabel("wall time of the integration [s]")
    ax.set_ylabel(f"relative error of probe {result['reference']['probe']}")
    ax.set_title(f"{result['scene']}: work precision")
    if lines:
        ax.legend(fontsize=7)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
