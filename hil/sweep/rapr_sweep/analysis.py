"""The sweep's analysis: per metric its distribution and failure rate against the base scenario's
assertions, standardised regression coefficients (SRC) ranking which parameter errors matter, the
thresholds' answers ("metric <= L for |error| up to Z"), PNG plots and OUT/sweep.md + summary.json.
"""
import json
import math
import os

import numpy as np
import pandas as pd


def _frame(spec, rows):
    recs = []
    for r in rows:
        d = {"id": r["id"], "rc": r["rc"], "hold": bool(r.get("assertions_hold", False))}
        d.update({"err:" + k: v for k, v in r.get("errors", {}).items()})
        d.update({k: v for k, v in (r.get("metrics") or {}).items()})
        for a in r.get("assertions") or []:
            d["pass:" + a["metric"]] = bool(a["pass"])
        recs.append(d)
    return pd.DataFrame.from_records(recs).sort_values("id").reset_index(drop=True)


def _metrics_of(spec, df):
    if spec.metrics:
        return [m for m in spec.metrics if m in df]
    ms = list((spec.scenario.get("assertions") or {}).keys()) + list(spec.thresholds.keys())
    return [m for m in dict.fromkeys(ms) if m in df]


def src(X, y):
    """Standardised regression coefficients of y on the columns of X (least squares on z-scores)
    and the regression's R^2. Columns without spread get NaN."""
    X = np.asarray(X, float)
    y = np.asarray(y, float)
    sx = X.std(axis=0, ddof=1)
    sy = y.std(ddof=1)
    out = np.full(X.shape[1], np.nan)
    if not (sy > 0) or len(y) < X.shape[1] + 2:
        return out, float("nan")
    keep = sx > 0
    Z = (X[:, keep] - X[:, keep].mean(axis=0)) / sx[keep]
    zy = (y - y.mean()) / sy
    b, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(zy)), Z]), zy, rcond=None)
    out[keep] = b[1:]
    pred = np.column_stack([np.ones(len(zy)), Z]) @ b
    r2 = 1 - np.sum((zy - pred) ** 2) / np.sum((zy - zy.mean()) ** 2)
    return out, float(r2)


def _fmt(v, unit=""):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    a = abs(v)
    if unit.endswith("_m") and a < 1:
        return f"{v * 1e3:.3g} mm"
    if a != 0 and (a < 1e-3 or a >= 1e5):
        return f"{v:.3e}"
    return f"{v:.4g}"


def _err_text(p, e):
    if p.mode == "relative":
        return f"{e * 100:.1f} %"
    return f"{e:.4g}"


def _param_of(spec, col):
    for p in spec.params:
        if col in p.columns:
            return p
    return None


def _limit_of(spec, m):
    if m in spec.thresholds:
        return spec.thresholds[m], "max"
    a = (spec.scenario.get("assertions") or {}).get(m)
    if isinstance(a, dict):
        if a.get("max") is not None:
            return float(a["max"]), "max"
        if a.get("min") is not None:
            return float(a["min"]), "min"
    return None, None


def answers(spec, df, metric, err_cols, nominal_value):
    """For `metric` with its limit L (threshold, else the scenario's assertion): the share of
    samples that miss L; per parameter the slope of a linear fit in raw units (all parameters at
    once), the error at which the fit crosses L with the other errors at nominal (starting from the
    measured nominal run), and the metric's largest value among the samples whose |error| of that
    parameter lies in each quarter of its sampled range."""
    lim, kind = _limit_of(spec, metric)
    if lim is None or metric not in df:
        return None
    y = df[metric].to_numpy(float)
    bad = (y > lim) if kind == "max" else (y < lim)
    bad |= ~np.isfinite(y)
    X = df[err_cols].to_numpy(float)
    A = np.column_stack([np.ones(len(y)), X])
    b, *_ = np.linalg.lstsq(A, y, rcond=None)
    y0 = nominal_value if nominal_value is not None and math.isfinite(nominal_value) else b[0]
    out = {"limit": lim, "kind": kind, "miss_share": float(bad.mean()), "nominal": y0,
           "intercept": float(b[0]), "per_param": {}}
    for j, c in enumerate(err_cols):
        slope = float(b[j + 1])
        cross = (lim - y0) / slope if slope != 0 else float("nan")
        e = X[:, j]
        edges = np.quantile(e, [0, 0.25, 0.5, 0.75, 1.0])
        bins = []
        for k in range(4):
            sel = (e >= edges[k]) & (e <= edges[k + 1])
            bins.append({"error_from": float(edges[k]), "error_to": float(edges[k + 1]),
                         "metric_mean": float(np.nanmean(y[sel])) if sel.any() else float("nan"),
                         "metric_max": float(np.nanmax(y[sel])) if sel.any() else float("nan"),
                         "miss_share": float(bad[sel].mean()) if sel.any() else float("nan")})
        first_miss = float(np.abs(e[bad]).min()) if bad.any() else float("nan")
        last_ok = float(np.abs(e[~bad]).max()) if (~bad).any() else float("nan")
        out["per_param"][c[4:]] = {"slope": slope, "crossing_error": float(cross), "bins": bins,
                                   "first_miss_abs_error": first_miss,
                                   "last_ok_abs_error": last_ok}
    return out


def write(spec, rows, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    df = _frame(spec, rows)
    nominal = df[df["id"] == -1]
    nominal = nominal.iloc[0] if len(nominal) and nominal.iloc[0]["rc"] in (0, 1) else None
    df = df[df["id"] >= 0]
    ran = df[df["rc"].isin([0, 1])].copy()
    err_cols = [c for c in df.columns if c.startswith("err:")]
    metrics = _metrics_of(spec, ran)
    summary = {"name": spec.name, "samples": int(len(df)), "ran": int(len(ran)),
               "could_not_run": int(len(df) - len(ran)),
               "failure_rate": float(1 - ran["hold"].mean()) if len(ran) else float("nan"),
               "assertion_failure_rate": {}, "metrics": {}, "src": {}, "answers": {},
               "nominal": ({m: float(nominal[m]) for m in df.columns
                            if m in nominal and not m.startswith(("err:", "pass:"))
                            and m not in ("id", "rc", "hold") and _isnum(nominal[m])}
                           if nominal is not None else None),
               "nominal_holds": bool(nominal["hold"]) if nominal is not None else None}
    for c in [c for c in ran.columns if c.startswith("pass:")]:
        summary["assertion_failure_rate"][c[5:]] = float(1 - ran[c].astype(float).mean())
    X = ran[err_cols].to_numpy(float)
    for m in metrics:
        y = ran[m].to_numpy(float)
        q = np.nanpercentile(y, [5, 50, 95]) if len(y) else [np.nan] * 3
        summary["metrics"][m] = {"mean": float(np.nanmean(y)), "std": float(np.nanstd(y, ddof=1)),
                                 "min": float(np.nanmin(y)), "p5": float(q[0]), "p50": float(q[1]),
                                 "p95": float(q[2]), "max": float(np.nanmax(y))}
        b, r2 = src(X, y)
        rank = lambda a: pd.DataFrame(a).rank().to_numpy(float)
        br, r2r = src(rank(X), rank(y).ravel()) if len(y) else (b, float("nan"))
        summary["src"][m] = {"r2": r2, "coef": {c[4:]: float(v) for c, v in zip(err_cols, b)},
                             "rank_r2": r2r,
                             "rank_coef": {c[4:]: float(v) for c, v in zip(err_cols, br)}}
        a = answers(spec, ran, m, err_cols,
                    summary["nominal"].get(m) if summary["nominal"] else None)
        if a:
            summary["answers"][m] = a
    # --- plots ---
    figs = []
    for m in metrics:
        lim, kind = _limit_of(spec, m)
        scale, unit = (1e3, "mm") if m.endswith("_m") else (1.0, "")
        coefs = summary["src"][m]["coef"]
        ranked = sorted(coefs, key=lambda k: -abs(coefs[k]) if math.isfinite(coefs[k]) else 0)
        y = ran[m].to_numpy(float) * scale
        pos = y[np.isfinite(y) & (y > 0)]
        logy = len(pos) == len(y) and len(y) > 0 and pos.max() > 30 * np.median(pos)
        shown = ranked[:6]
        ncol = 2 + len(shown)
        rows_ = 1 if ncol <= 4 else 2
        cols_ = ncol if rows_ == 1 else (ncol + 1) // 2
        fig, axs = plt.subplots(rows_, cols_, figsize=(3.3 * cols_, 3.1 * rows_), squeeze=False)
        axs = axs.ravel()
        for ax in axs[ncol:]:
            ax.axis("off")
        if logy:
            axs[0].hist(np.log10(y), bins=min(30, max(5, len(y) // 4)), color="#4477aa")
            axs[0].set_xlabel(f"log10 {m} [{unit}]" if unit else f"log10 {m}")
        else:
            axs[0].hist(y, bins=min(30, max(5, len(y) // 4)), color="#4477aa")
            axs[0].set_xlabel(f"{m} [{unit}]" if unit else m)
        if lim is not None:
            axs[0].axvline(np.log10(lim * scale) if logy else lim * scale, color="r", ls="--",
                           label=f"limit {lim * scale:.4g} {unit}")
            axs[0].legend(fontsize=7)
        axs[0].set_ylabel("samples")
        axs[0].set_title("distribution", fontsize=9)
        vals = [coefs[k] if math.isfinite(coefs[k]) else 0 for k in ranked][:12]
        axs[1].barh(range(len(vals))[::-1], vals, color="#ee7733")
        axs[1].set_yticks(range(len(vals))[::-1])
        axs[1].set_yticklabels([k[:20] for k in ranked[:12]], fontsize=7)
        axs[1].axvline(0, color="k", lw=0.5)
        axs[1].set_title(f"SRC (R² = {summary['src'][m]['r2']:.2f})", fontsize=9)
        col = np.where(ran["hold"].to_numpy(bool), "#228833", "#cc3311")
        for ax, k in zip(axs[2:], shown):
            p = _param_of(spec, k)
            rel = p is not None and p.mode == "relative"
            e = ran["err:" + k].to_numpy(float) * (100 if rel else 1)
            ax.scatter(e, y, s=8, c=col)
            if logy:
                ax.set_yscale("log")
            if lim is not None:
                ax.axhline(lim * scale, color="r", ls="--", lw=0.8)
            ax.set_xlabel(f"{k} error [{'%' if rel else 'abs'}]", fontsize=8)
            ax.set_ylabel(f"{m} [{unit}]" if unit else m, fontsize=8)
            ax.tick_params(labelsize=7)
        axs[2].set_title("red: assertions fail", fontsize=9)
        fig.suptitle(f"{spec.name}: {m}", fontsize=10)
        fig.tight_layout()
        fn = f"sweep_{m}.png"
        fig.savefig(os.path.join(out, fn), dpi=90)
        plt.close(fig)
        figs.append((m, fn))
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1, default=float)
    # --- sweep.md ---
    L = [f"# Sweep `{spec.name}`", "", spec.description, "",
         f"Base scenario `{os.path.relpath(spec.scenario_file, spec.root)}`, plant base robot "
         f"`{os.path.relpath(spec.robot_file, spec.root)}`, controller: {spec.controller} model; "
         f"{summary['samples']} samples ({spec.sampling}, seed {spec.seed}); "
         f"{summary['could_not_run']} could not run.", "",
         f"**Failure rate against the scenario's assertions: "
         f"{summary['failure_rate'] * 100:.1f} %** of {summary['ran']} runs.", ""]
    if summary["assertion_failure_rate"]:
        L += ["| assertion | failure rate |", "|---|---|"]
        for k, v in summary["assertion_failure_rate"].items():
            L.append(f"| `{k}` {_assert_text(spec, k)} | {v * 100:.1f} % |")
        L.append("")
    L += ["## Parameters", "", "| parameter | where | distribution | applied |", "|---|---|---|---|"]
    for p in spec.params:
        d = (f"normal(mean {p.mean:g}, σ {p.sigma:g})" if p.dist == "normal" else
             f"uniform[{p.low:g}, {p.high:g}]" if p.dist == "uniform" else
             f"lognormal(median {p.median:g}, σ {p.sigma:g})")
        paths = sorted({_pattern(l) for l in p.leaves})
        L.append(f"| `{p.name}` | {p.target}: `{'`, `'.join(paths)}` ({len(p.leaves)} leaves) | {d} "
                 f"| {p.mode}{', per element' if p.per_element else ', one draw for all'} |")
    L += ["", "## Metrics", "",
          "The nominal run has every parameter at its nominal value (assertions "
          f"{'hold' if summary['nominal_holds'] else 'FAIL'} there)." if summary["nominal"] else
          "No nominal run.", "",
          "| metric | nominal run | mean | p5 | median | p95 | max |", "|---|---|---|---|---|---|---|"]
    for m, st in summary["metrics"].items():
        nv = summary["nominal"].get(m) if summary["nominal"] else None
        L.append(f"| `{m}` | {_fmt(nv, m)} | {_fmt(st['mean'], m)} | {_fmt(st['p5'], m)} | "
                 f"{_fmt(st['p50'], m)} | {_fmt(st['p95'], m)} | {_fmt(st['max'], m)} |")
    L += ["", "## Sensitivities (standardised regression coefficients)", "",
          "SRC: the change of the metric, in standard deviations, per standard deviation of the "
          "parameter's error (linear regression on all parameters at once); R² says how much of the "
          "metric's variance the linear model explains (low R²: non-linear, see the plots). SRRC: the "
          "same on ranks (monotone but non-linear effects).", ""]
    for m in metrics:
        if not math.isfinite(summary["src"][m]["r2"]):
            L.append(f"- `{m}`: no spread (or too few samples), no coefficients")
            continue
        c = summary["src"][m]["coef"]
        ranked = sorted(c, key=lambda k: -abs(c[k]) if math.isfinite(c[k]) else 0)[:8]
        cr = summary["src"][m]["rank_coef"]
        L.append(f"- `{m}` (R² {summary['src'][m]['r2']:.2f}): " +
                 ", ".join(f"`{k}` {c[k]:+.2f}" for k in ranked) +
                 f"; on ranks (SRRC, R² {summary['src'][m]['rank_r2']:.2f}): " +
                 ", ".join(f"`{k}` {cr[k]:+.2f}" for k in ranked))
    if summary["answers"]:
        L += ["", "## Limits", "",
              "Per parameter (up to six, by |SRC|): the slope of a linear fit in raw units "
              "(all parameters at once), the error at which that fit crosses the limit with the "
              "other errors at nominal (from the nominal run's value), and the metric's mean, maximum "
              "and miss share among the samples in each quarter of the parameter's sampled error "
              "(the other parameters vary within each quarter).", ""]
        for m, a in summary["answers"].items():
            op = "≤" if a["kind"] == "max" else "≥"
            L.append(f"### `{m}` {op} {_fmt(a['limit'], m)}: missed by "
                     f"{a['miss_share'] * 100:.1f} % of the samples (nominal run {_fmt(a['nominal'], m)})")
            if a["miss_share"] == 0 and summary["metrics"][m]["std"] == 0:
                L += ["", "Never missed (the metric does not vary).", ""]
                continue
            L += ["", "| parameter | slope | fit crosses the limit at | every sample meets it for "
                  "\\|error\\| below | no sample meets it beyond \\|error\\| | by quarter of the "
                  "sampled error |", "|---|---|---|---|---|---|"]
            c = summary["src"][m]["coef"]
            for k in sorted(c, key=lambda k: -abs(c[k]) if math.isfinite(c[k]) else 0)[:6]:
                pp = a["per_param"].get(k)
                p = _param_of(spec, k)
                if pp is None or p is None:
                    continue
                rel = p.mode == "relative"
                slope = (f"{_fmt(pp['slope'] * 0.1, m)} per +10 %" if rel else
                         f"{_fmt(pp['slope'], m)} per +1")
                cr = pp["crossing_error"]
                crt = (_err_text(p, cr) if math.isfinite(cr) else "–")
                bins = "<br>".join(
                    f"{_err_text(p, bn['error_from'])}…{_err_text(p, bn['error_to'])}: mean "
                    f"{_fmt(bn['metric_mean'], m)}, max {_fmt(bn['metric_max'], m)}, "
                    f"{bn['miss_share'] * 100:.0f} % miss" for bn in pp["bins"])
                fm = pp["first_miss_abs_error"]
                fmt = _err_text(p, fm) if math.isfinite(fm) else "the whole range"
                lo = pp["last_ok_abs_error"]
                lot = _err_text(p, lo) if math.isfinite(lo) else "–"
                if a["miss_share"] == 0:
                    lot = "–"
                L.append(f"| `{k}` | {slope} | {crt} | {fmt} | {lot} | {bins} |")
            L.append("")
    L += ["", "## Plots", ""]
    for m, fn in figs:
        L += [f"![{m}]({fn})", ""]
    L += ["Files: `results.csv` / `results.jsonl` (one row per sample: the errors `err:*`, the "
          "values `val:*`, the metrics and assertions), `summary.json` (the figures above).", ""]
    path = os.path.join(out, "sweep.md")
    with open(path, "w") as f:
        f.write("\n".join(L))
    return path


def _isnum(v):
    try:
        return math.isfinite(float(v))
    except (TypeError, ValueError):
        return False


def _pattern(leaf):
    s = ""
    for t in leaf:
        s += "[*]" if isinstance(t, int) else (("." if s else "") + t)
    return s


def _assert_text(spec, k):
    a = (spec.scenario.get("assertions") or {}).get(k) or {}
    parts = []
    if a.get("min") is not None:
        parts.append(f"≥ {a['min']}")
    if a.get("max") is not None:
        parts.append(f"≤ {a['max']}")
    return " and ".join(parts)
