"""A campaign's results: ``runs.parquet``, ``summary.md``, figures and reproducers.

Rows come from the journal (what the runs measured) and the plan (what each run
was: its index, labels and varied inputs), so relabelling a controller or
adding runs to a spec never leaves stale names in the table. The failure flags
are computed here from the metrics and the spec's ``[failure]`` thresholds:
changing a threshold re-flags the finished runs without running them again.
"""

from __future__ import annotations

import json
import math
import os
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from .campaign import FAIL_FLAGS, TARGET_BACKENDS, RunInput, Spec, failure_flags, metrics_row

# the columns every row has, in this order; the varied inputs follow them, then the metrics
_FIXED = ("run_index", "run_key", "scenario", "controller", "controller_name", "mode", "told", "backend",
          "precision", "thrusters", "duration", "sample", "seed")
# after the varied inputs, in this order: the metrics, the run's outcome and the failure flags; any
# other column after them, sorted by name. The order never depends on where a row came from (a
# fresh run's dict, or the journal's JSON with its keys sorted), so a resumed or re-reported
# campaign writes the same file as an uninterrupted one.
_TAIL = (*metrics_row(None), "error", "error_kind", "input", *FAIL_FLAGS, "failed", "failure")


def build_rows(spec: Spec, runs: list[RunInput], records: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per finished run, in the spec's run order."""
    rows = []
    for r in runs:
        rec = records.get(r.key)
        if rec is None:
            continue
        row = dict(rec["row"])
        row.update({"run_index": r.index, "run_key": r.key, "scenario": r.scenario_label, "controller": r.label,
                    "controller_name": r.controller, "mode": r.mode, "sample": r.sample, **r.columns})
        row.update(failure_flags(row, spec.failure))
        rows.append(row)
    return rows


def column_order(spec: Spec, rows: list[dict[str, Any]]) -> list[str]:
    varied = [f"grid.{p}" for p, _, _ in spec.grid]
    for p in spec.params:
        varied += p.columns()
    present = {k for row in rows for k in row}
    head = set(_FIXED) | set(varied)
    tail = [k for k in _TAIL if k in present and k not in head]
    rest = sorted(present - head - set(tail))
    return list(_FIXED) + varied + tail + rest


def write_parquet(spec: Spec, rows: list[dict[str, Any]], path: Path) -> Path:
    """runs.parquet (written to a temporary name, then renamed: never half a file)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = column_order(spec, rows)
    arrays = {}
    for c in cols:
        vals = [row.get(c) for row in rows]
        if c in ("thrusters", "duration"):
            arrays[c] = pa.array(vals, type=pa.float64())
        elif vals and all(isinstance(v, (int, float)) and not isinstance(v, bool) or v is None for v in vals) \
                and any(isinstance(v, float) for v in vals):
            arrays[c] = pa.array([None if v is None else float(v) for v in vals], type=pa.float64())
        elif all(v is None for v in vals):
            arrays[c] = pa.array(vals, type=pa.string())
        else:
            arrays[c] = pa.array(vals)
    table = pa.table(arrays)
    table = table.replace_schema_metadata({"auvmpc.campaign": spec.name, "auvmpc.spec": spec.source})
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def read_rows(path: Path) -> list[dict[str, Any]]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()


# ------------------------------------------------------------------- summary


def _q(vals: list[float], p: float) -> float:
    v = [x for x in vals if isinstance(x, (int, float)) and not math.isnan(x)]
    return float(np.percentile(v, p)) if v else math.nan


def _m(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4f}"


def _val(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "[" + ", ".join(_val(x) for x in v) + "]"
    return str(v)


#: z of a two-sided 95 % interval (the normal quantile 0.975).
Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a rate k / n (95 % for the default z): (low, high); (nan, nan) for n = 0.

    center = (k + z^2/2) / (n + z^2), half = z sqrt(k (n - k) / n + z^2 / 4) / (n + z^2)
    (E. B. Wilson, J. Am. Stat. Assoc. 22, 1927): it stays inside [0, 1] and does not collapse to a
    point at k = 0 or k = n, unlike the normal approximation."""
    if n <= 0:
        return math.nan, math.nan
    z2 = z * z
    center = (k + z2 / 2) / (n + z2)
    half = z * math.sqrt(k * (n - k) / n + z2 / 4) / (n + z2)
    return max(0.0, center - half), min(1.0, center + half)


def _rate(k: int, n: int) -> str:
    lo, hi = wilson_interval(k, n)
    return "–" if n == 0 else f"{100 * k / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def rate_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per controller over every scenario: runs, failures, the failure rate and its 95 % Wilson interval,
    and the success rate's lower bound (1 - the failure rate's upper bound)."""
    out = []
    for c in dict.fromkeys(r["controller"] for r in rows):
        g = [r for r in rows if r["controller"] == c]
        k = sum(1 for r in g if r["failed"])
        lo, hi = wilson_interval(k, len(g))
        out.append({"controller": c, "count": len(g), "failures": k, "rate": k / len(g) if g else math.nan,
                    "ci_low": lo, "ci_high": hi, "success_low": 1.0 - hi})
    return out


def summary_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per scenario and controller: count, median / p95 / worst of the mean error, spread, failures."""
    groups: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    order: list[tuple[str, str]] = []
    for r in rows:
        k = (r["scenario"], r["controller"])
        if k not in groups:
            order.append(k)
        groups[k].append(r)
    out = []
    for k in order:
        g = groups[k]
        me = [r["mean_error"] for r in g]
        mx = [r["max_error"] for r in g]
        finite = [x for x in me if not math.isnan(x)]
        out.append({
            "scenario": k[0], "controller": k[1], "count": len(g),
            "median": _q(me, 50), "p5": _q(me, 5), "p95": _q(me, 95),
            "worst": max(finite) if finite else math.nan, "best": min(finite) if finite else math.nan,
            "max_error_median": _q(mx, 50), "max_error_worst": max([x for x in mx if not math.isnan(x)], default=math.nan),
            "failures": sum(1 for r in g if r["failed"]),
            "failure_ci": wilson_interval(sum(1 for r in g if r["failed"]), len(g)),
            "reasons": ", ".join(f"{f[5:]} {n}" for f in FAIL_FLAGS if (n := sum(1 for r in g if r[f]))),
        })
    return out


def summary_markdown(spec: Spec, rows: list[dict[str, Any]], n_planned: int, figures: list[Path],
                     reproducers: list[Path], out: Path) -> str:
    lines = [f"# Campaign {spec.name}", "",
             (f"Spec `{spec.source}`, campaign seed {spec.seed}; {len(rows)} of {n_planned} runs finished. "
             "Errors: the position error after `metric_start` (the paper's metric), in m; each run's mean "
             "error is one sample of the distributions below."), "",
             "## Per controller", "",
             ("| scenario | controller | runs | mean error: median | p5 | p95 | worst | max error: median | worst "
              "| failed | failure rate [95 % Wilson] |"),
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for s in summary_rows(rows):
        fail = f"{s['failures']}" + (f" ({s['reasons']})" if s["reasons"] else "")
        lines.append(f"| {s['scenario']} | {s['controller']} | {s['count']} | {_m(s['median'])} | {_m(s['p5'])} | "
                     f"{_m(s['p95'])} | {_m(s['worst'])} | {_m(s['max_error_median'])} | "
                     f"{_m(s['max_error_worst'])} | {fail} | {_rate(s['failures'], s['count'])} |")
    lines += ["", "## Failure rates", "",
              ("Per controller over every scenario: the failure rate with its 95 % Wilson score interval, and "
               "the lower bound of the success rate that interval gives."), "",
              "| controller | runs | failed | failure rate [95 % Wilson] | success rate at least |", "|---|---|---|---|---|"]
    for r in rate_rows(rows):
        lines.append(f"| {r['controller']} | {r['count']} | {r['failures']} | {_rate(r['failures'], r['count'])} | "
                     f"{100 * r['success_low']:.1f} % |")
    if spec.grid:
        lines += ["", "## Grid", "", "Median of the mean error (m) per grid point; failed runs in brackets.", ""]
        gcols = [f"grid.{p}" for p, _, _ in spec.grid]
        labels = list(dict.fromkeys((r["scenario"], r["controller"]) for r in rows))
        lines.append("| " + " | ".join(p for p, _, _ in spec.grid) + " | " +
                     " | ".join(f"{s} / {c}" for s, c in labels) + " |")
        lines.append("|" + "---|" * (len(gcols) + len(labels)))
        points = list(dict.fromkeys(json.dumps([r[c] for c in gcols]) for r in rows))
        for pt in points:
            vals = json.loads(pt)
            cells = []
            for s, c in labels:
                g = [r for r in rows if r["scenario"] == s and r["controller"] == c
                     and json.dumps([r[k] for k in gcols]) == pt]
                nf = sum(1 for r in g if r["failed"])
                cells.append(f"{_m(_q([r['mean_error'] for r in g], 50))}" + (f" [{nf}]" if nf else "") if g else "")
            lines.append("| " + " | ".join(_val(v) for v in vals) + " | " + " | ".join(cells) + " |")
    lines += ["", "## Failed runs", "",
              "A run fails when it stops with an error (`run`), gives non-finite values (`nan`), runs away "
              f"(max error > {spec.failure['runaway']:g} m: `runaway`), violates a hard constraint (`constraint`), "
              f"holds more than {spec.failure['held_qp']:g} QP solutions (`held_qp`), or exceeds the spec's error "
              "thresholds (`error`; "
              + (", ".join(f"{k} {v:g} m" for k, v in spec.failure.items() if k in ("mean_error", "max_error") and v is not None)
                 or "none set") + ").", ""]
    failed = [r for r in rows if r["failed"]]
    if not failed:
        lines.append("None.")
    else:
        lines += [(f"{len(failed)} failed; each has a scenario file in `failed/` that `python -m auvmpc sil` "
                  "runs alone (the command is in its first lines)."), "",
                  "| run | scenario | controller | why | mean error | max error | reproducer |", "|---|---|---|---|---|---|---|"]
        by_index = {int(p.name.split("-", 1)[0]): p for p in reproducers}
        for r in failed[:50]:
            rp = by_index.get(r["run_index"])
            lines.append(f"| {r['run_index']} | {r['scenario']} | {r['controller']} | {r['failure']} | "
                         f"{_m(r['mean_error'])} | {_m(r['max_error'])} | "
                         + (f"`{rp.relative_to(out)}`" if rp else "") + " |")
        if len(failed) > 50:
            lines.append(f"| … {len(failed) - 50} more in runs.parquet (column `failed`) | | | | | | |")
    if figures:
        lines += ["", "## Figures", ""] + [f"![{p.stem}]({p.relative_to(out)})" for p in figures]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- reproducer


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"not representable in a scenario file: {v!r}")
        r = repr(v)
        return r if ("." in r or "e" in r or "n" in r) else r + ".0"
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string is a JSON string for what scenarios hold
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table: the [[fault]] tables of a scenario's list
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(d: dict[str, Any], prefix: str = "") -> str:
    """A scenario table as TOML (floats as repr: read back bit for bit)."""
    scalars = [(k, v) for k, v in d.items() if not isinstance(v, dict)]
    tables = [(k, v) for k, v in d.items() if isinstance(v, dict)]
    lines = [f"{k} = {_toml_value(v)}" for k, v in scalars]
    text = ""
    if prefix and (scalars or not tables):
        text += f"\n[{prefix}]\n"
    text += "\n".join(lines) + ("\n" if lines else "")
    for k, v in tables:
        text += to_toml(v, f"{prefix}.{k}" if prefix else k)
    return text


def reproducer_command(r: RunInput, path: Path) -> str:
    cmd = f"python -m auvmpc sil --scenario {path} --controller {r.controller} --precision {r.precision}"
    if r.mode:
        cmd += f" --mode {r.mode}"
    if r.thrusters is not None:
        cmd += f" --thrusters {r.thrusters!r}"
    return cmd


def write_reproducers(runs: list[RunInput], rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """failed/<index>-<key>.toml for every failed run: its full scenario, the command in its first lines."""
    d = out / "failed"
    by_key = {r.key: r for r in runs}
    paths = []
    for row in rows:
        if not row["failed"]:
            continue
        r = by_key[row["run_key"]]
        p = d / f"{r.index:05d}-{r.key[:12]}.toml"
        d.mkdir(parents=True, exist_ok=True)
        head = [(f"# Reproducer of campaign run {r.index} (key {r.key}): {r.scenario_label} / {r.label}, "
                f"backend {r.backend}"),
                f"# failed: {row['failure']}; mean error {_m(row['mean_error'])} m, max {_m(row['max_error'])} m"
                + (f"; error: {row['error']}" if row.get("error") else ""),
                f"# run it alone: {reproducer_command(r, p)}"]
        if r.backend in TARGET_BACKENDS:
            head.append(f"# through the firmware: python -m hil_sim --target {TARGET_BACKENDS[r.backend]} "
                        f"--scenario {p} "
                        f"--precision {r.precision} --thruster-tau {r.thrusters!r}")
        p.write_text("\n".join(head) + "\n" + to_toml(r.scenario), encoding="utf-8")
        paths.append(p)
    return paths


# ------------------------------------------------------------------- figures


def write_figures(spec: Spec, rows: list[dict[str, Any]], out: Path) -> list[Path]:
    """Error CDF per controller, failures over the sampled parameters, the grid as a heat map."""
    from .plots import campaign_figures

    return campaign_figures(spec, rows, out / "figures")


def report(spec: Spec, runs: list[RunInput], records: dict[str, dict[str, Any]], out: Path,
           figures: bool = True) -> dict[str, Any]:
    """Write runs.parquet, summary.md, figures and reproducers; returns the rows and paths."""
    rows = build_rows(spec, runs, records)
    out.mkdir(parents=True, exist_ok=True)
    pq_path = write_parquet(spec, rows, out / "runs.parquet")
    repro = write_reproducers(runs, rows, out)
    figs = write_figures(spec, rows, out) if figures and rows else []
    (out / "summary.md").write_text(summary_markdown(spec, rows, len(runs), figs, repro, out), encoding="utf-8")
    return {"rows": rows, "parquet": pq_path, "reproducers": repro, "figures": figs, "summary": out / "summary.md"}
