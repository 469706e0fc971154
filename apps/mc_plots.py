"""trnsim mc: plots of one Monte Carlo campaign folder.

Embedded into the trnsim binary at build time (apps/CMakeLists.txt) and run by
`trnsim mc` / `trnsim mc merge` with TRNSIM_PLOT_PYTHON. Usage: mc_plots.py DIR.
Reads DIR/runs.csv, DIR/mc_summary.json and the terrain_map.csv of the first
run folder that has one, and writes DIR/plots/{landing_dispersion,
landing_error,propellant,touchdown_speeds,nees}.png (and nav_comparison.png
for a campaign whose runs have a baseline estimator, nav.baseline), each
saved to NAME.partial.png and renamed.
Exit codes: 0 done, 2 malformed input (message on stderr), 3 numpy/matplotlib missing.
"""

import csv
import json
import math
import os
import sys


def fail(message, code=2):
    print("trnsim mc plots: " + message, file=sys.stderr)
    sys.exit(code)


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:
    fail("%s cannot import numpy/matplotlib (%s); install python3-matplotlib" % (sys.executable, e), 3)


def save(fig, plots_dir, name):
    partial = os.path.join(plots_dir, name + ".partial.png")
    fig.savefig(partial, dpi=110)
    plt.close(fig)
    os.replace(partial, os.path.join(plots_dir, name + ".png"))


def column(rows, name):
    out = []
    for r in rows:
        v = r.get(name, "")
        out.append(float(v) if v not in ("", None) else float("nan"))
    return np.array(out, dtype=float)


def no_data(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes)


def ellipse_xy(el):
    if el is None or el.get("semi_major_m") is None:
        return None
    t = np.linspace(0.0, 2.0 * math.pi, 361)
    a, b = el["semi_major_m"], el["semi_minor_m"]
    ang = math.radians(el["angle_deg"] or 0.0)
    x = a * np.cos(t)
    y = b * np.sin(t)
    return (el["center_e_m"] + x * math.cos(ang) - y * math.sin(ang),
            el["center_n_m"] + x * math.sin(ang) + y * math.cos(ang))


def plot_dispersion(camp_dir, rows, summary, plots_dir):
    """Left: the touchdown points and the 3-sigma ellipse on the topography of
    the first run's terrain_map.csv (km); right: a zoom on the points (m)."""
    fig, (ax, az) = plt.subplots(1, 2, figsize=(14, 6.5))
    e = column(rows, "touchdown_e_m")
    n = column(rows, "touchdown_n_m")
    ok = np.isfinite(e) & np.isfinite(n)
    el = summary.get("landing_error", {}).get("ellipse_3sigma")
    exy = ellipse_xy(el)
    terrain = None
    for r in rows:
        p = os.path.join(camp_dir, "runs", "run_%05d" % int(r["run"]), "terrain_map.csv")
        if os.path.exists(p):
            terrain = p
            break
    if terrain is not None:
        with open(terrain) as f:
            m = list(csv.DictReader(f))
        count = len(m)
        k = int(round(math.sqrt(count)))
        if k >= 2 and k * k == count:
            te = column(m, "east_m").reshape(k, k) / 1000.0
            tn = column(m, "north_m").reshape(k, k) / 1000.0
            th = column(m, "height_m").reshape(k, k)
            if np.isfinite(th).any():
                cf = ax.contourf(te, tn, th, levels=20, cmap="terrain")
                ax.contour(te, tn, th, levels=20, colors="k", linewidths=0.3, alpha=0.5)
                fig.colorbar(cf, ax=ax, label="terrain height above ellipsoid [m] (%s)" %
                             os.path.basename(os.path.dirname(terrain)))
    else:
        no_data(ax, "no terrain_map.csv in the runs")
    for a, scale in ((ax, 1000.0), (az, 1.0)):
        a.plot([0.0], [0.0], "*", color="yellow", mec="k", ms=14, label="target", zorder=2)
        a.plot(e[ok] / scale, n[ok] / scale, "o", color="red", mec="k", ms=4, zorder=3,
               label="touchdown (%d runs)" % ok.sum())
        if exy is not None:
            a.plot(exy[0] / scale, exy[1] / scale, "b-", lw=1.5, zorder=4, label="3-sigma ellipse")
        a.set_aspect("equal")
        a.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_title("Landing dispersion on the topography: %s, %d runs" %
                 (summary.get("scenario", "?"), summary.get("runs", 0)))
    # Zoom: the points and the ellipse around their centre, at least 1 mm across.
    xs = list(e[ok]) + ([] if exy is None else list(exy[0]))
    ys = list(n[ok]) + ([] if exy is None else list(exy[1]))
    if xs:
        cx, cy = 0.5 * (min(xs) + max(xs)), 0.5 * (min(ys) + max(ys))
        half = max(1e-3, 0.6 * max(max(xs) - min(xs), max(ys) - min(ys)))
        az.set_xlim(cx - half, cx + half)
        az.set_ylim(cy - half, cy + half)
        az.ticklabel_format(useOffset=False, style="sci", scilimits=(-3, 4))
    az.set_xlabel("east of the target [m]")
    az.set_ylabel("north of the target [m]")
    az.set_title("Touchdown points and 3-sigma ellipse (zoom)")
    az.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, plots_dir, "landing_dispersion")


def hist_cdf(plots_dir, name, title, series):
    fig, axes = plt.subplots(len(series), 2, figsize=(10, 3.6 * len(series)), squeeze=False)
    for row, (label, x) in enumerate(series):
        x = x[np.isfinite(x)]
        ah, ac = axes[row]
        if len(x) == 0:
            no_data(ah, "no data")
            no_data(ac, "no data")
        else:
            ah.hist(x, bins=max(5, min(40, int(math.sqrt(len(x))) * 2)), color="tab:blue",
                    edgecolor="k")
            xs = np.sort(x)
            ac.step(xs, np.arange(1, len(xs) + 1) / len(xs), where="post")
            ac.set_ylim(0, 1.02)
        ah.set_xlabel(label)
        ah.set_ylabel("runs")
        ac.set_xlabel(label)
        ac.set_ylabel("cumulative fraction")
        ah.grid(alpha=0.3)
        ac.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    save(fig, plots_dir, name)


def plot_nees(rows, summary, plots_dir):
    fig, ax = plt.subplots(figsize=(9, 4.5))
    nees = column(rows, "nav_nees_mean")
    runs = column(rows, "run")
    ok = np.isfinite(nees)
    info = summary.get("nees", {})
    if ok.any():
        nav = summary.get("nav", {})
        flying = nav.get("estimator", "filter")
        ax.plot(runs[ok], nees[ok], "o", ms=4, label="mean NEES per run (%s)" % flying)
        base = column(rows, "baseline_nav_nees_mean")
        bok = np.isfinite(base)
        if bok.any():
            ax.plot(runs[bok], base[bok], "x", ms=4, color="tab:red",
                    label="%s (baseline, same measurements)"
                    % nav.get("baseline", {}).get("estimator", "baseline"))
        ax.set_yscale("log")
        ax.axhline(6.0, color="k", lw=1, label="expected (6 states)")
        band = info.get("band_95")
        if band and band[0] is not None:
            ax.axhspan(band[0], band[1], color="tab:green", alpha=0.2,
                       label="95 %% band of the mean over %d runs" % info.get("runs", 0))
        ax.axhline(info.get("mean", float("nan")), color="tab:red", lw=1, ls="--",
                   label="campaign mean")
        ax.legend(fontsize=8)
    else:
        no_data(ax, "no navigation covariance in these runs\n(perfect navigation: NEES undefined)")
    ax.set_xlabel("run")
    ax.set_ylabel("NEES")
    ax.set_title("Navigation consistency across runs")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save(fig, plots_dir, "nees")


def plot_nav_comparison(rows, summary, plots_dir):
    """Per run, the touchdown estimate error of the flying estimator against
    its baseline's on the same measurements (nav.baseline), position and
    velocity; only for campaigns with a baseline."""
    dp, bp = column(rows, "nav_position_error_m"), column(rows, "baseline_nav_position_error_m")
    dv, bv = column(rows, "nav_velocity_error_mps"), column(rows, "baseline_nav_velocity_error_mps")
    if not (np.isfinite(dp) & np.isfinite(bp)).any():
        return
    nav = summary.get("nav", {})
    flying = nav.get("estimator", "filter")
    baseline = nav.get("baseline", {}).get("estimator", "baseline")
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax, a, b, unit, what in ((axes[0], dp, bp, "m", "position"),
                                 (axes[1], dv, bv, "m/s", "velocity")):
        ok = np.isfinite(a) & np.isfinite(b) & (a > 0) & (b > 0)
        if not ok.any():
            no_data(ax, "no %s errors" % what)
            continue
        better = int(np.sum(a[ok] < b[ok]))
        ax.loglog(b[ok], a[ok], "o", ms=4, alpha=0.7)
        lo = min(a[ok].min(), b[ok].min()) / 1.5
        hi = max(a[ok].max(), b[ok].max()) * 1.5
        ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="equal")
        ax.set_xlim(lo, hi)
        ax.set_ylim(lo, hi)
        ax.set_xlabel("%s (baseline) touchdown %s error [%s]" % (baseline, what, unit))
        ax.set_ylabel("%s (flying) touchdown %s error [%s]" % (flying, what, unit))
        ax.set_title("%s smaller in %d of %d runs" % (flying, better, int(ok.sum())), fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("Navigation estimate error at touchdown, per run: %s against %s on the same "
                 "measurements" % (flying, baseline))
    fig.tight_layout()
    save(fig, plots_dir, "nav_comparison")


def main():
    if len(sys.argv) != 2:
        fail("usage: mc_plots.py CAMPAIGN_DIR")
    camp_dir = sys.argv[1]
    runs_csv = os.path.join(camp_dir, "runs.csv")
    summary_json = os.path.join(camp_dir, "mc_summary.json")
    if not os.path.exists(runs_csv) or not os.path.exists(summary_json):
        fail("%s: no runs.csv / mc_summary.json (not an aggregated campaign?)" % camp_dir)
    with open(runs_csv) as f:
        rows = list(csv.DictReader(f))
    with open(summary_json) as f:
        summary = json.load(f)
    plots_dir = os.path.join(camp_dir, "plots")
    os.makedirs(plots_dir, exist_ok=True)
    plot_dispersion(camp_dir, rows, summary, plots_dir)
    hist_cdf(plots_dir, "landing_error", "Landing error",
             [("position error [m]", column(rows, "position_error_m"))])
    hist_cdf(plots_dir, "propellant", "Propellant used",
             [("propellant used [kg]", column(rows, "propellant_used_kg"))])
    hist_cdf(plots_dir, "touchdown_speeds", "Touchdown velocities",
             [("vertical speed [m/s]", column(rows, "vertical_speed_mps")),
              ("horizontal speed [m/s]", column(rows, "horizontal_speed_mps"))])
    plot_nees(rows, summary, plots_dir)
    plot_nav_comparison(rows, summary, plots_dir)


if __name__ == "__main__":
    main()
