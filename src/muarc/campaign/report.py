"""The campaign report: summary tables, distributions, sensitivity scatter, paired heat maps.

:func:`write_report` writes ``report.html`` and ``report.md`` (the
:mod:`muarc.report.document` style of ``muarc reproduce``), the PNGs under
``figures/`` and the numbers under ``summary.json``.

Groups.  Runs are summarised per combination of the categorical (string or
boolean) grid parameters, or per grid point when there are at most 8 and
none is categorical, or all together.

Paired comparison (``[report] compare``).  Two runs are a pair when they
share the draw (hence the random parameters) and every grid value except the
compared one.  Per heat-map cell the report gives the median over pairs of
``metric(A) / metric(B)`` and the fraction of pairs where A is smaller (a
diverged run counts as infinitely large; a tie as half a win).
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from muarc.campaign.registry import Case
from muarc.campaign.spec import CampaignSpec

__all__ = ["columns", "group_runs", "paired_comparison", "summary_rows", "write_report"]

_QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)
_MAX_GROUPS_BY_POINT = 8


def columns(table) -> dict[str, np.ndarray]:
    """An Arrow table as ``{name: numpy array}`` (nulls of float columns as NaN).

    Parameters
    ----------
    table : pyarrow.Table

    Returns
    -------
    dict

    Examples
    --------
    >>> import pyarrow as pa
    >>> from muarc.campaign.report import columns
    >>> cols = columns(pa.table({"run": [0, 1], "y": pa.array([1.5, None], pa.float64())}))
    >>> cols["run"].tolist(), cols["y"].tolist()
    ([0, 1], [1.5, nan])
    """
    out = {}
    for name in table.column_names:
        col = table.column(name)
        out[name] = col.to_numpy(zero_copy_only=False) if col.num_chunks else np.array([])
    return out


def _fmt_value(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def group_runs(spec: CampaignSpec, cols: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``{label: boolean mask}`` of the runs of each group (see the module docstring).

    Parameters
    ----------
    spec : CampaignSpec
    cols : mapping
        Result columns (:func:`columns`).

    Returns
    -------
    dict

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.report import group_runs
    >>> _ = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                        settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> cols = {"run": np.arange(3), "point": np.array([0, 1, 0]), "a": np.array([1.0, 2.0, 1.0])}
    >>> {k: m.tolist() for k, m in group_runs(spec, cols).items()}
    {'a=1': [True, False, True], 'a=2': [False, True, False]}
    """
    n = cols["run"].size
    cat = [
        name
        for name, values in spec.grid
        if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    ]
    if cat:
        keys = [tuple(_fmt_value(cols[c][i]) for c in cat) for i in range(n)]
        combos = [tuple(_fmt_value(v) for v in combo) for combo in _ordered(spec, cat)]
        return {", ".join(k): np.array([key == k for key in keys], dtype=bool) for k in combos}
    if 1 < spec.n_points <= _MAX_GROUPS_BY_POINT:
        point = cols["point"]
        return {
            ", ".join(f"{k}={_fmt_value(v)}" for k, v in spec.point(g).items()): point == g
            for g in range(spec.n_points)
        }
    return {"all runs": np.ones(n, dtype=bool)}


def _ordered(spec: CampaignSpec, names: list[str]) -> list[tuple]:
    import itertools

    grid = dict(spec.grid)
    return list(itertools.product(*(grid[n] for n in names)))


def _display(case: Case, metric: str) -> tuple[float, str]:
    return case.display.get(metric, (1.0, case.unit(metric)))


def summary_rows(
    spec: CampaignSpec, case: Case, cols: Mapping[str, np.ndarray]
) -> dict[str, dict[str, Any]]:
    """Per group: runs, diverged, failed, failure rate and quantiles of each report metric.

    Quantiles are over the runs that finished (display units of the case).

    Parameters
    ----------
    spec : CampaignSpec
    case : Case
    cols : mapping
        Result columns.

    Returns
    -------
    dict

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.report import summary_rows
    >>> case = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                           settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> cols = {"run": np.arange(4), "point": np.array([0, 1, 0, 1]),
    ...         "a": np.array([1.0, 2.0, 1.0, 2.0]),
    ...         "y": np.array([1.0, 2.0, 3.0, 1.5]),
    ...         "diverged": np.zeros(4, bool), "status": np.array(["ok"] * 4)}
    >>> row = summary_rows(spec, case, cols)["a=1"]
    >>> row["runs"], row["failed"], row["y"]["q50"]
    (2, 0, 2.0)
    """
    out: dict[str, dict[str, Any]] = {}
    status = np.asarray(cols["status"]).astype(str)
    for label, mask in group_runs(spec, cols).items():
        n = int(mask.sum())
        div = int(np.count_nonzero(mask & (status == "diverged")))
        fail = int(np.count_nonzero(mask & (status == "failed")))
        row: dict[str, Any] = {
            "runs": n,
            "diverged": div,
            "failed": fail,
            "failure_rate": (div + fail) / n if n else float("nan"),
        }
        for m in spec.report.metrics:
            scale, unit = _display(case, m)
            v = scale * cols[m][mask & (status == "ok")]
            v = v[np.isfinite(v)]
            q = np.quantile(v, _QUANTILES) if v.size else np.full(len(_QUANTILES), np.nan)
            row[m] = {
                "unit": unit,
                "n": int(v.size),
                "min": float(v.min()) if v.size else None,
                "max": float(v.max()) if v.size else None,
                **{f"q{round(100 * p):02d}": float(x) for p, x in zip(_QUANTILES, q, strict=True)},
            }
        out[label] = row
    return out


def paired_comparison(spec: CampaignSpec, cols: Mapping[str, np.ndarray], metric: str) -> dict:
    """Median ratio A/B and win fraction of A over pairs, per heat-map cell and panel.

    Returns ``{"x": values, "y": values, "panels": {title: {"ratio": (ny, nx),
    "win": (ny, nx), "pairs": (ny, nx), "median_a": ..., "median_b": ...}}}``
    (numpy arrays); without a heat map, one 1×1 cell per panel.

    Parameters
    ----------
    spec : CampaignSpec
        With a ``[report]`` ``compare`` parameter and two ``values``.
    cols : mapping
        Result columns.
    metric : str
        Metric compared.

    Examples
    --------
    >>> import numpy as np
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.report import paired_comparison
    >>> _ = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                        settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]},
    ...                    "report": {"compare": "a", "values": [1.0, 2.0]}})
    >>> cols = {"run": np.arange(4), "draw": np.array([0, 0, 1, 1]),
    ...         "a": np.array([1.0, 2.0, 1.0, 2.0]),
    ...         "y": np.array([1.0, 2.0, 3.0, 1.5]), "status": np.array(["ok"] * 4)}
    >>> cell = paired_comparison(spec, cols, "y")["panels"]["all"]
    >>> float(cell["ratio"][0, 0]), float(cell["win"][0, 0])  # median A/B, A better in half
    (1.25, 0.5)
    """
    rep = spec.report
    a_val, b_val = rep.values
    grid = dict(spec.grid)
    hx, hy = rep.heatmap if rep.heatmap else (None, None)
    xs = list(grid[hx]) if hx else [None]
    ys = list(grid[hy]) if hy else [None]
    others = [n for n in grid if n not in (rep.compare, hx, hy)]
    comp = cols[rep.compare]
    v = np.where(np.asarray(cols["status"]).astype(str) == "ok", cols[metric], np.inf)
    v = np.where(np.isnan(v), np.inf, v)
    key_cols = [cols[n] for n in ("draw", *[n for n in grid if n != rep.compare])]
    pairs: dict[tuple, list] = {}
    for i in range(comp.size):
        side = 0 if comp[i] == a_val else 1 if comp[i] == b_val else None
        if side is None:
            continue
        key = tuple(c[i] for c in key_cols)
        pairs.setdefault(key, [None, None])[side] = i
    names = ["draw", *[n for n in grid if n != rep.compare]]
    cells: dict[tuple, list[tuple[float, float]]] = defaultdict(list)
    for key, (ia, ib) in pairs.items():
        if ia is None or ib is None:
            continue
        k = dict(zip(names, key, strict=True))
        panel = tuple(k[n] for n in others)
        cells[(panel, k.get(hx), k.get(hy))].append((v[ia], v[ib]))
    panels = {}
    for panel in _ordered(spec, others) if others else [()]:
        title = ", ".join(f"{n}={_fmt_value(val)}" for n, val in zip(others, panel, strict=True))
        shape = (len(ys), len(xs))
        res = {k: np.full(shape, np.nan) for k in ("ratio", "win", "median_a", "median_b")}
        res["pairs"] = np.zeros(shape, dtype=int)
        for iy, yv in enumerate(ys):
            for ix, xv in enumerate(xs):
                pr = np.array(cells.get((tuple(panel), xv, yv), []), dtype=float).reshape(-1, 2)
                if not pr.size:
                    continue
                a, b = pr[:, 0], pr[:, 1]
                fin = np.isfinite(a) & np.isfinite(b) & (b > 0)
                res["pairs"][iy, ix] = a.size
                res["win"][iy, ix] = float(np.mean((a < b) + 0.5 * (a == b)))
                if fin.any():
                    res["ratio"][iy, ix] = float(np.median(a[fin] / b[fin]))
                res["median_a"][iy, ix] = float(np.median(a))
                res["median_b"][iy, ix] = float(np.median(b))
        panels[title or "all"] = res
    return {"x": xs, "y": ys, "x_name": hx, "y_name": hy, "panels": panels}


def _num(x: float | None, digits: int = 3) -> str:
    if x is None or not np.isfinite(x):
        return "–"
    return f"{x:.0f}" if abs(x) >= 10**digits else f"{x:.{digits}g}"


def _cell(r: dict, iy: int, ix: int) -> str:
    """``0.73 (100 %)``: median ratio and share of wins of one heat-map cell."""
    if not r["pairs"][iy, ix]:
        return "–"
    ratio = r["ratio"][iy, ix]
    text = f"{ratio:.2f}" if np.isfinite(ratio) else "–"
    return f"{text} ({100 * r['win'][iy, ix]:.0f} %)"


def _setting_text(spec: CampaignSpec, case: Case) -> list[str]:
    changed = [
        f"{k} = {_fmt_value(v)}"
        for k, v in spec.settings
        if k not in dict(spec.grid) and k not in dict(spec.random) and v != case.settings.get(k)
    ]
    out = [
        f"Case {spec.case!r}: {case.description}" if case.description else f"Case {spec.case!r}.",
        f"{spec.runs} random draw(s) × {spec.n_points} grid point(s) = {spec.n_runs} runs; "
        f"seed {spec.seed} (fingerprint {spec.fingerprint()}).",
    ]
    if changed:
        out.append("Settings changed from the case's defaults: " + "; ".join(changed) + ".")
    if spec.grid:
        out.append(
            "Grid: "
            + "; ".join(
                f"{k} ({case.unit(k)}) ∈ {{{', '.join(map(_fmt_value, v))}}}"
                if case.unit(k)
                else f"{k} ∈ {{{', '.join(map(_fmt_value, v))}}}"
                for k, v in spec.grid
            )
            + "."
        )
    if spec.random:
        out.append(
            "Random parameters (the same draws at every grid point): "
            + "; ".join(
                f"{k} ~ {d.describe()}" + (f" {case.unit(k)}" if case.unit(k) else "")
                for k, d in spec.random
            )
            + "."
        )
    out.append(
        "Results: pyarrow.parquet.read_table('results.parquet') or "
        "pandas.read_parquet('results.parquet'), one row per run (metrics in SI units, "
        "null for diverged or failed runs)."
    )
    return out


def write_report(out: Path, spec: CampaignSpec, case: Case, table) -> Path:
    """Write report.html, report.md, summary.json and figures/ into ``out``; returns the HTML.

    Parameters
    ----------
    out : Path
        Existing folder.
    spec : CampaignSpec
    case : Case
    table : pyarrow.Table
        The results (:func:`muarc.campaign.store.read_results`).

    Returns
    -------
    Path
        ``report.html``.

    Examples
    --------
    >>> from pathlib import Path
    >>> from muarc.campaign import Case, parse_spec, register_case
    >>> from muarc.campaign.report import write_report
    >>> from muarc.campaign.runner import run_campaign
    >>> from muarc.campaign.store import read_results
    >>> case = register_case(Case("doc-line", lambda s, p, seed: {"y": s["a"]},
    ...                           settings={"a": 1.0}, metrics=("y",)))
    >>> spec = parse_spec({"case": "doc-line", "runs": 2, "grid": {"a": [1.0, 2.0]}})
    >>> _ = run_campaign(spec, "rep", workers=1, quiet=True, report=False)
    >>> write_report(Path("rep"), spec, case, read_results("rep")).name
    'report.html'
    """
    from muarc.report.document import Section, write_documents

    out = Path(out)
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    cols = columns(table)
    groups = group_runs(spec, cols)
    rows = summary_rows(spec, case, cols)
    sections = [Section("Campaign", paragraphs=_setting_text(spec, case))]
    sections.append(_summary_section(spec, case, table, rows))
    sections += _distribution_sections(spec, case, cols, groups, figs)
    summary: dict[str, Any] = {"groups": rows}
    if spec.report.compare:
        section, summary["comparison"] = _comparison_section(spec, case, cols, figs)
        sections.append(section)
    text = json.dumps(_clean(summary), indent=1, default=_json, allow_nan=False)
    (out / "summary.json").write_text(text, "utf-8")
    html, _ = write_documents(out, f"Campaign {spec.name}", sections)
    return html


def _summary_section(spec, case, table, rows):
    """The outcome table and one table of quantiles per reported metric."""
    from muarc.report.document import Section, Table

    outcome = Table(
        "Outcomes",
        ["group", "runs", "diverged", "failed", "failure rate"],
        [
            [
                g,
                str(r["runs"]),
                str(r["diverged"]),
                str(r["failed"]),
                f"{100 * r['failure_rate']:.1f} %",
            ]
            for g, r in rows.items()
        ],
        note=f"{table.num_rows} of {spec.n_runs} runs in the results.",
    )
    tables = [outcome]
    qh = ["5 %", "25 %", "median", "75 %", "95 %"]
    for m in spec.report.metrics:
        unit = _display(case, m)[1]
        tables.append(
            Table(
                f"{m} ({unit})" if unit else m,
                ["group", "runs", "min", *qh, "max"],
                [
                    [
                        g,
                        str(r[m]["n"]),
                        _num(r[m]["min"]),
                        *[_num(r[m][f"q{round(100 * p):02d}"]) for p in _QUANTILES],
                        _num(r[m]["max"]),
                    ]
                    for g, r in rows.items()
                ],
            )
        )
    return Section("Summary", tables=tables)


def _distribution_sections(spec, case, cols, groups, figs):
    """Histograms and CDFs per metric, and each metric against the varied parameters."""
    from muarc.campaign.figures import plot_distributions, plot_scatter
    from muarc.report.document import Figure, Section

    dist_figs, scat_figs = [], []
    status_ok = np.asarray(cols["status"]).astype(str) == "ok"
    numeric = [
        n
        for n, v in spec.grid
        if all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
    ] + [n for n, _ in spec.random]
    for m in spec.report.metrics:
        scale, unit = _display(case, m)
        y = np.where(status_ok, scale * cols[m], np.nan)
        p = plot_distributions(
            figs / f"dist_{m}.png", {g: y[k] for g, k in groups.items()}, m, unit
        )
        dist_figs.append(
            Figure(
                f"figures/{p.name}", f"{m}: histogram and empirical CDF per group (finished runs)"
            )
        )
        if numeric:
            params = {n: (np.asarray(cols[n], float), case.unit(n)) for n in numeric}
            p = plot_scatter(figs / f"scatter_{m}.png", params, y, m, unit, groups)
            scat_figs.append(Figure(f"figures/{p.name}", f"{m} against each varied parameter"))
    sections = [Section("Distributions", figures=dist_figs)]
    if scat_figs:
        sections.append(Section("Sensitivity to the varied parameters", figures=scat_figs))
    return sections


def _comparison_section(spec, case, cols, figs):
    """The paired comparison of ``report.compare``'s two values: the section, its numbers."""
    from muarc.campaign.figures import plot_heatmaps
    from muarc.report.document import Figure, Section, Table

    rep = spec.report
    a, b = rep.values
    comp_tables, comp_figs = [], []
    numbers = {"parameter": rep.compare, "a": a, "b": b, "metrics": {}}
    for m in rep.metrics:
        pc = paired_comparison(spec, cols, m)
        numbers["metrics"][m] = {
            "x": pc["x_name"],
            "x_values": pc["x"],
            "y": pc["y_name"],
            "y_values": pc["y"],
            "panels": {
                t: {k: np.asarray(v).tolist() for k, v in r.items()}
                for t, r in pc["panels"].items()
            },
        }
        for title, r in pc["panels"].items():
            hdr = [
                f"{pc['y_name']} \\ {pc['x_name']}" if pc["x_name"] else "",
                *[_fmt_value(x) for x in pc["x"]],
            ]
            comp_tables.append(
                Table(
                    f"{m}: median {a}/{b} ratio (share of pairs where {a} is better) — {title}",
                    hdr,
                    [
                        [
                            _fmt_value(yv),
                            *[_cell(r, iy, ix) for ix in range(len(pc["x"]))],
                        ]
                        for iy, yv in enumerate(pc["y"])
                    ],
                )
            )
        if rep.heatmap:
            xu, yu = case.unit(pc["x_name"]), case.unit(pc["y_name"])
            p = plot_heatmaps(
                figs / f"compare_{m}.png",
                pc["x"],
                pc["y"],
                {t: (r["ratio"], r["win"]) for t, r in pc["panels"].items()},
                xlabel=f"{pc['x_name']} ({xu})" if xu else pc["x_name"],
                ylabel=f"{pc['y_name']} ({yu})" if yu else pc["y_name"],
                title=f"{m}: where {a} beats {b} (blue: median ratio < 1)",
                ratio_label=f"median {m}({a}) / {m}({b})",
            )
            comp_figs.append(
                Figure(
                    f"figures/{p.name}",
                    (
                        f"{m}: median over paired runs (same random draw) of "
                        f"{m}({a})/{m}({b}) per cell (colour, log scale; blue = {a} better) "
                        f"and the share of pairs where {a} is better (text)."
                    ),
                )
            )
    section = Section(
        f"Paired comparison: {a} against {b}",
        paragraphs=[
            f"Pairs share the random draw and every grid value except "
            f"{rep.compare}; a diverged or failed run counts as worse than any "
            "finished one."
        ],
        tables=comp_tables,
        figures=comp_figs,
    )
    return section, numbers


def _clean(o: Any) -> Any:
    """NaN/inf -> None, recursively (strict JSON)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, float | np.floating):
        return float(o) if np.isfinite(o) else None
    if isinstance(o, np.generic):
        return o.item()
    return o


def _json(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)
