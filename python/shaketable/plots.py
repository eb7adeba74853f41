"""Heat maps of a sweep: max |PSD deviation vs bare| over specimen frequency
and mass ratio, under each compensator, and the DOB's difference (dob - none).
Every run is measured against the bare table under its own compensator.

One set per (preset, damping ratio, signal). Files, in the sweep's directory:
  heatmap-<group>-nodob.{png,svg}          compensator none (dob_enabled false)
  heatmap-<group>-dob.{png,svg}            the paper's DOB
  heatmap-<group>-dob_corrected.{png,svg}, heatmap-<group>-load_cell.{png,svg}
  heatmap-<group>-diff.{png,svg}           dob - none (blue: the DOB helps, red: it hurts)
  heatmap-<group>-panels.{png,svg}         none, dob and diff side by side
  heatmap-<group>-compensators.{png,svg}   every compensator side by side, one colour scale
with <group> = <preset>-z<zeta>-T<duration>-seed<seed>; each file only when its
runs are in the table. A full grid is drawn as cells, a random sample as
coloured points.

Sized for print: at the saved size (one panel 6.4 × 4.2 in) cell labels are
7.5 pt and axis text 9–10 pt. The paper's specimens are marked by outlining
their cells, so the outline never covers a cell's label.
"""

import pathlib
import sys

import numpy as np

from .runs import COMPENSATORS

METRIC = "vs_bare_max_abs_dev_db"
# Panel title of each compensator.
TITLE = {"none": "none (dob_enabled = false)", "dob": "dob (the paper's DOB)",
         "dob_corrected": "dob_corrected (exact observer)", "load_cell": "load_cell (measured base force)"}
# The shared scale of the compensators figure [dB]: 0.5 dB is the target of the
# new compensators, 3 dB the usual tolerance of a random-vibration test.
LEVELS = (0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0, 6.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0)
# Table 1's specimens (M_b = 590 kg on M_t = 2700 kg), marked on the maps.
PAPER_SPECIMENS = [(3.860, 590.0 / 2700.0, "3.9 Hz"), (6.552, 590.0 / 2700.0, "6.6 Hz"),
                   (13.203, 590.0 / 2700.0, "13.2 Hz")]


def _edges(v, log):
    v = np.asarray(sorted(v), dtype=float)
    if v.size == 1:
        return np.array([v[0] / 1.25, v[0] * 1.25]) if log else np.array([v[0] - 0.5, v[0] + 0.5])
    x = np.log(v) if log else v
    mid = (x[1:] + x[:-1]) / 2
    e = np.r_[x[0] - (mid[0] - x[0]), mid, x[-1] + (x[-1] - mid[-1])]
    return np.exp(e) if log else e


def _is_grid(df):
    nf, nm = df["f_hz"].nunique(), df["mass_ratio"].nunique()
    return nf * nm == len(df) and len(df.drop_duplicates(["f_hz", "mass_ratio"])) == len(df)


CELL_PT = 7.5  # cell labels, points at the saved size


def _outline_paper_cells(ax, fe, me):
    """Outline the grid cell that holds each of the paper's specimens."""
    from matplotlib.patches import Rectangle

    for f, mr, _ in PAPER_SPECIMENS:
        j, i = np.searchsorted(fe, f) - 1, np.searchsorted(me, mr) - 1
        if 0 <= j < len(fe) - 1 and 0 <= i < len(me) - 1:
            ax.add_patch(Rectangle((fe[j], me[i]), fe[j + 1] - fe[j], me[i + 1] - me[i], fill=False,
                                   ec="magenta", lw=1.8, zorder=3))


def _label(z, fine):
    text = f"{z:.2f}" if fine and z < 0.995 else f"{z:.1f}"
    return text.replace("-0.00", "0.00").replace("-0.0", "0.0")


def _panel(ax, df, value, title, cmap, norm, mr_log, annotate, fine=False):
    if _is_grid(df):
        piv = df.pivot(index="mass_ratio", columns="f_hz", values=value).sort_index().sort_index(axis=1)
        fe, me = _edges(piv.columns, True), _edges(piv.index, mr_log)
        m = ax.pcolormesh(fe, me, piv.values, cmap=cmap, norm=norm, shading="flat")
        if annotate and piv.size <= 160:
            for i, mr in enumerate(piv.index):
                for j, f in enumerate(piv.columns):
                    z = piv.values[i, j]
                    if np.isfinite(z):
                        rgba = m.to_rgba(z)
                        lum = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2]
                        ax.text(np.sqrt(fe[j] * fe[j + 1]), np.sqrt(me[i] * me[i + 1]) if mr_log else (me[i] + me[i + 1]) / 2,
                                _label(z, fine), ha="center", va="center", fontsize=CELL_PT,
                                color="black" if lum > 0.5 else "white")
        ax.set_xlim(fe[0], fe[-1])
        ax.set_ylim(me[0], me[-1])
        _outline_paper_cells(ax, fe, me)
    else:
        m = ax.scatter(df["f_hz"], df["mass_ratio"], c=df[value], cmap=cmap, norm=norm, s=40, edgecolors="k",
                       linewidths=0.3)
        for f, mr, _ in PAPER_SPECIMENS:  # points carry no labels, so a ring covers nothing
            ax.plot(f, mr, marker="o", mfc="none", mec="magenta", ms=9, mew=1.3)
    ax.set_xscale("log")
    if mr_log:
        ax.set_yscale("log")
    ax.set_xlabel("specimen natural frequency f [Hz]", fontsize=10)
    ax.set_ylabel("mass ratio M_b / M_t", fontsize=10)
    ax.tick_params(labelsize=9)
    ax.set_title(title, fontsize=10)
    from matplotlib.ticker import FuncFormatter, LogLocator

    ax.xaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
    ax.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x:g}"))
    ax.xaxis.set_minor_formatter(FuncFormatter(lambda x, _: ""))
    if mr_log:
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:g}"))
        ax.yaxis.set_minor_formatter(FuncFormatter(lambda y, _: ""))
    return m


def figures(table, metric=METRIC, annotate=True):
    """Every heat map of `table`, as jobs for `render`: (file stem, kind,
    arguments), plain data only, so that a job can be drawn in another process."""
    jobs = []
    s = table[(table["kind"] == "specimen") & table[metric].notna()]
    s = s[np.isfinite(s[metric].astype(float))]
    for (preset, zeta, dur, seed), g in s.groupby(["preset", "zeta", "duration_s", "seed"]):
        name = f"heatmap-{preset}-z{zeta:g}-T{dur:g}-seed{seed}"
        by = {c: g[g["compensator"] == c][["f_hz", "mass_ratio", metric]] for c in COMPENSATORS}
        by = {c: df for c, df in by.items() if len(df)}
        empty = g.iloc[:0][["f_hz", "mass_ratio", metric]]
        off, on = by.get("none", empty), by.get("dob", empty)
        both = off.merge(on, on=["f_hz", "mass_ratio"], suffixes=("_off", "_on"))
        both["diff"] = both[f"{metric}_on"] - both[f"{metric}_off"]
        mr_log = bool((g["mass_ratio"].astype(float) > 0).all())
        vmax = float(np.nanmax(g[metric])) if len(g) else 1.0
        norm = ("linear", max(vmax, 1e-3))
        dmax = float(np.nanmax(np.abs(both["diff"]))) if len(both) else 1.0
        dnorm = ("two-slope", max(dmax, 1e-3))
        sub = f"({preset}, ζ = {zeta:g}, {dur:g} s signal; outlined: the paper's specimens)"
        panels = [
            ("nodob", off, metric, f"max |PSD dev. vs bare| [dB], no DOB\n{sub}", "viridis", norm),
            ("dob", on, metric, f"max |PSD dev. vs bare| [dB], with DOB\n{sub}", "viridis", norm),
            ("diff", both, "diff", f"DOB − no DOB [dB] (blue: DOB helps)\n{sub}", "RdBu_r", dnorm),
        ]
        panels = [p for p in panels if len(p[1])]
        singles = panels + [(c, by[c], metric, f"max |PSD dev. vs bare| [dB], {c}\n{sub}", "viridis", norm)
                            for c in ("dob_corrected", "load_cell") if c in by]
        for panel in singles:
            jobs.append((f"{name}-{panel[0]}", "panels", {"panels": [panel], "mr_log": mr_log, "annotate": annotate}))
        if len(panels) > 0:
            jobs.append((f"{name}-panels", "panels", {"panels": panels, "mr_log": mr_log, "annotate": annotate}))
        if by:
            sub = f"{preset} preset, ζ = {zeta:g}, {dur:g} s signal, seed {seed}; outlined: the paper's specimens"
            jobs.append((f"{name}-compensators", "compensators",
                         {"by": by, "metric": metric, "mr_log": mr_log, "subtitle": sub, "annotate": annotate}))
    return jobs


def heatmaps(table, out, metric=METRIC, formats=("png", "svg"), dpi=150, annotate=True, client=None, log=None):
    """Draw the heat maps of every group of `table` into the directory `out`;
    returns the files written. With `client` (a distributed.Client), its
    workers draw them, a figure each, and this process writes the files;
    where they cannot (a worker with an older package), this process draws
    them, and `log` (default: stderr) says why."""
    out = pathlib.Path(out)
    jobs = figures(table, metric, annotate)
    drawn = None
    if client is not None and len(jobs) > 1:
        try:
            drawn = _draw_on(client, jobs, formats, dpi)
        except Exception as exc:
            say = log or (lambda msg: print(msg, file=sys.stderr))
            say(f"heat maps: the workers could not draw them ({type(exc).__name__}: {exc}); drawing them here")
    if drawn is None:
        drawn = [render(job, formats, dpi) for job in jobs]
    files = []
    for parts in drawn:
        for file_name, data in parts:
            path = out / file_name
            path.write_bytes(data)
            files.append(path)
    return files


def _draw_on(client, jobs, formats, dpi):
    # The figures with the most panels first, so that no worker is left
    # drawing a large one alone at the end.
    order = sorted(range(len(jobs)), key=lambda i: -_panel_count(jobs[i]))
    futures = client.map(render, [jobs[i] for i in order], formats=formats, dpi=dpi, pure=False)
    drawn = [None] * len(jobs)
    for i, parts in zip(order, client.gather(futures)):
        drawn[i] = parts
    return drawn


def _panel_count(job):
    _, kind, args = job
    return len(args["panels"]) if kind == "panels" else len(args["by"])


def render(job, formats=("png", "svg"), dpi=150):
    """One job of `figures`, drawn: [(file name, its bytes)], one per format."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stem, kind, args = job
    fig = _panels_figure(plt, **args) if kind == "panels" else _compensators_figure(plt, **args)
    try:
        return _save(fig, stem, formats, dpi)
    finally:
        plt.close(fig)


def _norm(spec):
    from matplotlib.colors import Normalize, TwoSlopeNorm

    kind, top = spec
    return Normalize(0.0, top) if kind == "linear" else TwoSlopeNorm(0.0, -top, top)


def _panels_figure(plt, panels, mr_log, annotate):
    """One panel 6.4 × 4.2 in, or several side by side, each with its colour bar."""
    if len(panels) == 1:
        fig, axes = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True, squeeze=False)
    else:
        fig, axes = plt.subplots(1, len(panels), figsize=(6.4 * len(panels), 4.4), constrained_layout=True,
                                 squeeze=False)
    for ax, (_, df, value, title, cmap, norm) in zip(axes[0], panels):
        m = _panel(ax, df, value, title, cmap, _norm(norm), mr_log, annotate)
        fig.colorbar(m, ax=ax, label="dB")
    return fig


def _compensators_figure(plt, by, metric, mr_log, subtitle, annotate):
    """One panel per compensator (`by`: compensator -> its runs), on one colour
    scale with one colour bar."""
    from matplotlib.colors import BoundaryNorm

    comps = [c for c in COMPENSATORS if c in by]
    vmax = max(float(np.nanmax(by[c][metric])) for c in comps)
    levels = [v for v in LEVELS if v < vmax] + [next((v for v in LEVELS if v >= vmax), vmax)]
    if len(levels) < 2:
        levels = [0.0, max(vmax, LEVELS[1])]
    cmap = plt.get_cmap("viridis")
    norm = BoundaryNorm(levels, cmap.N)
    # Two columns for four panels, so the figure keeps a page's proportions.
    ncols = len(comps) if len(comps) <= 3 else 2
    nrows = -(-len(comps) // ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.6 * ncols + 1.0, 3.7 * nrows + 0.5), sharex=True,
                             sharey=True, constrained_layout=True, squeeze=False)
    for ax, c in zip(axes.flat, comps):
        m = _panel(ax, by[c], metric, TITLE[c], cmap, norm, mr_log, annotate, fine=True)
        ax.label_outer()
    for ax in list(axes.flat)[len(comps):]:
        ax.set_visible(False)
    cb = fig.colorbar(m, ax=axes.ravel().tolist(), ticks=levels, shrink=0.9,
                      label="max |PSD deviation vs bare table|, 0.5–20 Hz [dB]")
    cb.ax.set_yticklabels([f"{v:g}" for v in levels])
    cb.ax.tick_params(labelsize=9)
    fig.suptitle(f"Each compensator against the bare table under the same compensator\n({subtitle})", fontsize=10)
    return fig


def _save(fig, stem, formats, dpi):
    import io

    parts = []
    for i, ext in enumerate(formats):
        if i == 1:
            # The layout the first format's draw found holds for the others (it is
            # in points, whatever the dpi): laying out again would double the time.
            fig.set_layout_engine("none")
        kw = {"dpi": dpi} if ext == "png" else {}
        if ext == "svg":
            kw["metadata"] = {"Date": None}  # the same sweep gives the same file
        buf = io.BytesIO()
        fig.savefig(buf, format=ext, **kw)
        parts.append((f"{stem}.{ext}", buf.getvalue()))
    return parts
