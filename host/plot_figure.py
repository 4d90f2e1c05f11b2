#!/usr/bin/env python3
"""Draws one cakeflow figure with matplotlib (Agg, no display).

    python3 plot_figure.py FIGURE.json OUT.png

FIGURE.json is the data file host/plot.cpp writes beside the figure (see plot.hpp for its fields:
title, xlabel, ylabel, logx, zero_line, diagonal, width, height, series[] with label, color, line,
x, y, yerr; null stands for a NaN or infinite value). OUT.png is written as an 8-bit RGB PNG of
exactly width x height pixels, with no timestamp or software version in it, so the same data gives
the same bytes on the same matplotlib. The file is fsynced; the caller renames it into place.

Exit status: 0 done, 2 bad arguments or data file, 3 matplotlib (or Pillow) missing, 1 anything else.
Errors go to stderr in one line each; the caller puts them into its exception.
"""
import json
import math
import os
import sys
import textwrap
import warnings

# Values beyond this are treated like inf (their spans would overflow), as the old renderer did.
HUGE = 1e300
# Marker shapes by series index (circle, square, diamond, triangle), as the old renderer had them.
MARKERS = ["o", "s", "D", "^"]
REF_LINE = "#666666"
GRID = "#e6e6e6"


def fail(code, msg):
    sys.stderr.write("plot_figure.py: " + msg + "\n")
    sys.exit(code)


def usable(v):
    return v is not None and isinstance(v, (int, float)) and math.isfinite(v) and abs(v) < HUGE


def literal(text):
    """Text drawn as given: '$' would start matplotlib's math mode."""
    return str(text).replace("$", r"\$")


def points(s, logx):
    """(x, y, err) of the usable points of a series; err is NaN where there is no error bar."""
    xs, ys, es = s.get("x") or [], s.get("y") or [], s.get("yerr") or []
    out = []
    for i in range(min(len(xs), len(ys))):
        x, y = xs[i], ys[i]
        if not usable(x) or not usable(y) or (logx and not x > 0):
            continue
        e = es[i] if i < len(es) else None
        e = abs(e) if usable(e) else math.nan
        out.append((float(x), float(y), e))
    return out


def span(values, log):
    """Axis limits for the values: degenerate ranges widened, then a 5 % margin on each side."""
    vals = [math.log10(v) for v in values if v > 0] if log else list(values)
    if not vals:
        lo, hi = (0.0, 1.0)
    else:
        lo, hi = min(vals), max(vals)
        mag = max(abs(lo), abs(hi))
        if not hi - lo > 1e-12 * mag or hi - lo < 1e-290:
            d = 0.5 if log else (0.1 * mag if mag > 1e-290 else 1.0)
            c = 0.5 * (lo + hi)
            lo, hi = c - d, c + d
    m = 0.05 * (hi - lo)
    lo, hi = lo - m, hi + m
    return (10.0 ** lo, 10.0 ** hi) if log else (lo, hi)


def draw(spec, out_path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        from matplotlib.figure import Figure
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        import numpy as np
        from PIL import Image
    except ImportError as e:
        fail(3, "matplotlib is not available to %s (%s); install it: apt-get install python3-matplotlib "
             "(./setup does)" % (sys.executable, e))
    matplotlib.rcdefaults()  # a user's matplotlibrc must not change the figure

    W, H = int(spec.get("width", 800)), int(spec.get("height", 600))
    logx = bool(spec.get("logx"))
    # Everything (text, lines, markers) scales with the figure: 800 x 600 px is matplotlib's own
    # 8 x 6 in at 100 dpi. The epsilon keeps W / dpi * dpi from truncating to W - 1.
    dpi = 100.0 * min(4.0, max(0.5, math.sqrt(W * H / (800.0 * 600.0))))
    fig = Figure(figsize=((W + 1e-6) / dpi, (H + 1e-6) / dpi), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.grid(True, color=GRID, linewidth=0.8, zorder=0)
    ax.set_axisbelow(True)
    if logx:
        ax.set_xscale("log")
        # An axis within 0.001 .. 10000 is labelled with plain numbers (1, 10, 100), as the old
        # figures had it; a wider one with 10^k throughout.
        from matplotlib.ticker import LogFormatterSciNotation

        class Plain(LogFormatterSciNotation):
            def __call__(self, x, pos=None):
                s = super().__call__(x, pos)
                lo, hi = sorted(self.axis.get_view_interval())
                plain = lo > 0 and math.floor(math.log10(lo)) >= -3 and math.ceil(math.log10(hi)) <= 4
                return "%g" % x if s and plain else s

        ax.xaxis.set_major_formatter(Plain(10.0))
        ax.xaxis.set_minor_formatter(Plain(10.0, labelOnlyBase=False))

    series = spec.get("series") or []
    pts = [points(s, logx) for s in series]
    allx = [p[0] for ps in pts for p in ps]
    ally = [v for ps in pts for p in ps
            for v in ((p[1],) if math.isnan(p[2]) else (p[1], p[1] - p[2], p[1] + p[2]))]
    if spec.get("zero_line"):
        ally.append(0.0)
    if spec.get("diagonal"):  # one range for x and y (on a log x axis, only its positive part)
        both = allx + ([v for v in ally if v > 0] if logx else ally)
        allx, ally = both, both
    ax.set_xlim(*span(allx, logx))
    ax.set_ylim(*span(ally, False))
    x0, x1 = ax.get_xlim()

    if spec.get("zero_line"):
        ax.axhline(0.0, color=REF_LINE, linewidth=1.0, zorder=1)
    if spec.get("diagonal"):
        u = np.geomspace(x0, x1, 200) if logx else np.array([x0, x1])
        ax.plot(u, u, color=REF_LINE, linewidth=1.0, linestyle=(0, (6, 4)), zorder=1,
                scalex=False, scaley=False)

    for k, (s, ps) in enumerate(zip(series, pts)):
        color = s.get("color", "#1f77b4")
        label = literal(s.get("label") or "")
        legend = label if label else "_nolegend_"
        with_err = [p for p in ps if not math.isnan(p[2])]
        if with_err:
            ax.errorbar([p[0] for p in with_err], [p[1] for p in with_err], yerr=[p[2] for p in with_err],
                        fmt="none", ecolor=color, elinewidth=1.0, capsize=3, zorder=2)
        if s.get("line"):
            ps = sorted(ps, key=lambda p: p[0])  # stable: equal x keep their order
            ax.plot([p[0] for p in ps], [p[1] for p in ps], color=color, linewidth=1.5, label=legend,
                    zorder=3, scalex=False, scaley=False)
            if ps and all(p[:2] == ps[0][:2] for p in ps):  # a line through one spot: a dot
                ax.plot([ps[0][0]], [ps[0][1]], marker="o", markersize=4, color=color, zorder=3,
                        scalex=False, scaley=False)
        else:
            ax.plot([p[0] for p in ps], [p[1] for p in ps], linestyle="none", marker=MARKERS[k % 4],
                    markersize=5, color=color, label=legend, zorder=3, scalex=False, scaley=False)

    # Titles and labels wider than the figure are wrapped, not cut off.
    chars = max(10, int(W / (0.62 * fig.dpi * 12 / 72)))
    if spec.get("title"):
        ax.set_title("\n".join(textwrap.wrap(literal(spec["title"]), chars)) or " ", fontsize=12)
    if spec.get("xlabel"):
        ax.set_xlabel("\n".join(textwrap.wrap(literal(spec["xlabel"]), int(chars * 1.2))))
    if spec.get("ylabel"):
        ax.set_ylabel("\n".join(textwrap.wrap(literal(spec["ylabel"]), int(chars * 1.2 * H / W))))
    if any(s.get("label") for s in series):
        ax.legend(loc="best", framealpha=0.9, edgecolor="#bbbbbb")

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # e.g. a 64 px figure too small for the layout
        try:
            fig.set_layout_engine("tight", pad=0.6)
        except AttributeError:  # matplotlib < 3.6
            fig.set_tight_layout({"pad": 0.6})
        fig.canvas.draw()
    rgba = np.asarray(fig.canvas.buffer_rgba())
    if rgba.shape[:2] != (H, W):
        fail(1, "matplotlib drew %d x %d px instead of %d x %d" % (rgba.shape[1], rgba.shape[0], W, H))
    img = Image.fromarray(np.ascontiguousarray(rgba[:, :, :3]), "RGB")
    with open(out_path, "wb") as f:
        img.save(f, format="PNG", optimize=False, compress_level=6)  # no text chunks: no date, no version
        f.flush()
        os.fsync(f.fileno())


def main(argv):
    if len(argv) != 3:
        fail(2, "usage: plot_figure.py FIGURE.json OUT.png")
    try:
        with open(argv[1], "rb") as f:
            spec = json.loads(f.read().decode("utf-8", errors="replace"))
    except (OSError, ValueError) as e:
        fail(2, "cannot read %s: %s" % (argv[1], e))
    if not isinstance(spec, dict):
        fail(2, "%s: not a JSON object" % argv[1])
    try:
        draw(spec, argv[2])
    except SystemExit:
        raise
    except Exception as e:  # one line for the caller's message, not a traceback
        fail(1, "%s: %s" % (type(e).__name__, e))


if __name__ == "__main__":
    main(sys.argv)
