"""trnsim report: plots of one run directory (the reference's Figures 3, 4, 7, 8, 9).

Embedded into the trnsim binary at build time (apps/CMakeLists.txt) and run by
`trnsim report DIR` with TRNSIM_PLOT_PYTHON. Usage: report_plots.py RUN_DIR.
Reads RUN_DIR/trajectory.csv (required), events.json (or summary.json's
"events"), sensors/altimeter.csv, sensors/velocimeter.csv and terrain_map.csv
(each optional: a missing input gives a plot that says so) and writes
RUN_DIR/plots/{altitude,altimeter,velocimeter_horizontal,velocimeter_vertical,
topo_map}.png, each saved to NAME.partial.png and renamed; a run on the
navigation filter (nav/estimate.csv with a covariance) also gets
plots/nav_errors.png (each estimate-error component with its +-3 sigma, and
the baseline estimator's of nav/baseline_estimate.csv on the same axes), and
a run with sensors/trn.csv plots/trn.png (fix error with 3 sigma, availability,
inliers).
Exit codes: 0 done, 2 malformed input (message on stderr), 3 numpy/matplotlib missing.
"""

import csv
import json
import math
import os
import sys


def fail(message, code=2):
    print("trnsim report: " + message, file=sys.stderr)
    sys.exit(code)


try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # reported by trnsim as exit 1
    fail("%s cannot import numpy/matplotlib (%s); install python3-matplotlib" % (sys.executable, e), 3)

TRAJECTORY_COLUMNS = [
    "t_s", "phase", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "east_m", "north_m", "up_m",
    "lat_deg", "lon_deg", "altitude_m", "height_m", "speed_mps", "mass_kg", "thrust_n", "throttle",
]
ALTIMETER_COLUMNS = ["t_s", "valid", "truth_range_m", "measured_range_m", "truth_height_m"]
VELOCIMETER_COLUMNS = [
    "t_s", "valid", "truth_e_mps", "truth_n_mps", "truth_u_mps",
    "measured_e_mps", "measured_n_mps", "measured_u_mps",
]
TERRAIN_MAP_COLUMNS = ["east_m", "north_m", "height_m"]
CIRCLE_RADIUS_M = 10000.0


def read_csv(path, required, text_columns=()):
    """Columns of a CSV file as numpy arrays (text columns as lists)."""
    try:
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
    except OSError as e:
        fail("%s: %s" % (path, e.strerror))
    if not rows:
        fail("%s: empty file (no header)" % path)
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        fail("%s: missing column(s) %s" % (path, ", ".join(missing)))
    body = rows[1:]
    for i, r in enumerate(body):
        if len(r) != len(header):
            fail("%s:%d: %d fields, expected %d" % (path, i + 2, len(r), len(header)))
    cols = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        if name in text_columns:
            cols[name] = values
            continue
        try:
            cols[name] = np.array([float(v) for v in values], dtype=float)
        except ValueError as e:
            fail("%s: column %s: %s" % (path, name, e))
    return cols


def read_events(run_dir):
    for name, key in (("events.json", None), ("summary.json", "events")):
        path = os.path.join(run_dir, name)
        if not os.path.exists(path):
            continue
        try:
            with open(path) as f:
                data = json.load(f)
        except (OSError, ValueError) as e:
            fail("%s: %s" % (path, e))
        if key is not None:
            data = data.get(key, []) if isinstance(data, dict) else []
        if not isinstance(data, list):
            fail("%s: expected a list of events" % path)
        events = []
        for e in data:
            if isinstance(e, dict) and "name" in e and "time_s" in e:
                events.append((str(e["name"]), float(e["time_s"])))
        return events
    return []


def save(fig, plots_dir, name):
    final = os.path.join(plots_dir, name + ".png")
    partial = os.path.join(plots_dir, name + ".partial.png")
    fig.savefig(partial, format="png", dpi=110)
    plt.close(fig)
    os.replace(partial, final)


def mark_events(ax, events, t_min, t_max, label=True):
    # Labels closer than 3 % of the span to the previous one are merged into it.
    min_gap = 0.03 * max(t_max - t_min, 1e-9)
    groups = []  # [time of the first event, [names]]
    for name, t in sorted(events, key=lambda e: e[1]):
        if t_min <= t <= t_max:
            ax.axvline(t, color="0.4", lw=0.8, ls="--")
            if groups and t - groups[-1][0] < min_gap:
                groups[-1][1].append(name)
            else:
                groups.append([t, [name]])
    if label:
        for t, names in groups:
            ax.text(t, 0.98, " " + ", ".join(names), transform=ax.get_xaxis_transform(),
                    rotation=90, va="top", ha="left", fontsize=7, color="0.3")


def no_data(ax, message):
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center", color="0.4")


def plot_altitude(traj, events, plots_dir):
    t, alt, hgt = traj["t_s"], traj["altitude_m"], traj["height_m"]
    fig, axes = plt.subplots(2, 1, figsize=(9, 7.5))
    ax = axes[0]
    ax.plot(t, alt / 1000.0, label="altitude above ellipsoid")
    ax.plot(t, hgt / 1000.0, label="height above surface")
    ax.set_ylabel("km")
    ax.set_title("Altitude and height above the surface")
    if len(t):
        mark_events(ax, events, t.min(), t.max())
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(True, alpha=0.3)
    # Powered descent: from PDI (or the start) to the end, in metres.
    t0 = next((te for n, te in events if n == "pdi"), t.min() if len(t) else 0.0)
    sel = t >= t0
    ax = axes[1]
    ax.plot(t[sel], alt[sel], label="altitude above ellipsoid")
    ax.plot(t[sel], hgt[sel], label="height above surface")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("m")
    ax.set_title("Powered descent")
    if sel.any():
        mark_events(ax, events, t[sel].min(), t[sel].max())
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, plots_dir, "altitude")


def truth_vs_sensor(plots_dir, name, title, ylabel, t, truth, measured, valid, events, extra=None):
    fig, axes = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    ax = axes[0]
    if t is None or not valid.any():
        no_data(ax, "no valid samples" if t is not None else "no sensor log in this run")
        no_data(axes[1], "")
    else:
        tv = t[valid]
        ax.plot(tv, truth[valid], label="truth", lw=1.5)
        ax.plot(tv, measured[valid], ".", ms=2, label="sensor")
        if extra is not None:
            ax.plot(tv, extra[1][valid], lw=0.8, ls=":", label=extra[0])
        mark_events(ax, events, tv.min(), tv.max())
        ax.legend(loc="best", fontsize=8)
        err = measured[valid] - truth[valid]
        axes[1].plot(tv, err, ".", ms=2, color="C3")
        axes[1].axhline(0.0, color="0.5", lw=0.8)
        mark_events(axes[1], events, tv.min(), tv.max(), label=False)
        rms = math.sqrt(float(np.mean(err * err)))
        axes[1].set_title("sensor - truth (RMS %.3g, %d valid samples)" % (rms, int(valid.sum())),
                          fontsize=9)
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    axes[1].set_ylabel("error [%s]" % ylabel.split("[")[-1].rstrip("]") if "[" in ylabel else "error")
    axes[1].set_xlabel("time [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    save(fig, plots_dir, name)


def plot_altimeter(run_dir, events, plots_dir):
    path = os.path.join(run_dir, "sensors", "altimeter.csv")
    if not os.path.exists(path):
        truth_vs_sensor(plots_dir, "altimeter", "Altimeter: truth vs sensor range", "range [m]",
                        None, None, None, None, events)
        return
    a = read_csv(path, ALTIMETER_COLUMNS)
    valid = (a["valid"] != 0) & np.isfinite(a["measured_range_m"])
    truth_vs_sensor(plots_dir, "altimeter", "Altimeter: truth vs sensor range along the beam",
                    "range [m]", a["t_s"], a["truth_range_m"], a["measured_range_m"], valid, events,
                    extra=("truth height above surface", a["truth_height_m"]))


def plot_velocimeter(run_dir, events, plots_dir):
    path = os.path.join(run_dir, "sensors", "velocimeter.csv")
    if not os.path.exists(path):
        for name, title in (("velocimeter_horizontal", "horizontal speed"),
                            ("velocimeter_vertical", "vertical velocity")):
            truth_vs_sensor(plots_dir, name, "Velocimeter: truth vs sensor " + title, "[m/s]",
                            None, None, None, None, events)
        return
    v = read_csv(path, VELOCIMETER_COLUMNS)
    valid = (v["valid"] != 0) & np.isfinite(v["measured_e_mps"])
    th = np.hypot(v["truth_e_mps"], v["truth_n_mps"])
    mh = np.hypot(v["measured_e_mps"], v["measured_n_mps"])
    truth_vs_sensor(plots_dir, "velocimeter_horizontal",
                    "Velocimeter: truth vs sensor horizontal speed sqrt(E^2 + N^2)", "speed [m/s]",
                    v["t_s"], th, mh, valid, events)
    truth_vs_sensor(plots_dir, "velocimeter_vertical",
                    "Velocimeter: truth vs sensor vertical velocity (Up)", "velocity [m/s]",
                    v["t_s"], v["truth_u_mps"], v["measured_u_mps"], valid, events)


def plot_topo_map(run_dir, traj, plots_dir):
    fig, ax = plt.subplots(figsize=(8, 7))
    path = os.path.join(run_dir, "terrain_map.csv")
    extent_km = None
    if os.path.exists(path):
        m = read_csv(path, TERRAIN_MAP_COLUMNS)
        count = len(m["east_m"])
        n = int(round(math.sqrt(count)))
        if n < 2 or n * n != count:
            fail("%s: %d rows do not form a square grid" % (path, count))
        e = m["east_m"].reshape(n, n) / 1000.0
        nn = m["north_m"].reshape(n, n) / 1000.0
        h = m["height_m"].reshape(n, n)
        if np.isfinite(h).any():
            cf = ax.contourf(e, nn, h, levels=20, cmap="terrain")
            ax.contour(e, nn, h, levels=20, colors="k", linewidths=0.3, alpha=0.5)
            fig.colorbar(cf, ax=ax, label="terrain height above ellipsoid [m]")
        extent_km = (e.min(), e.max(), nn.min(), nn.max())
    else:
        no_data(ax, "no terrain_map.csv in this run")
    th = np.linspace(0.0, 2.0 * math.pi, 361)
    r_km = CIRCLE_RADIUS_M / 1000.0
    ax.plot(r_km * np.cos(th), r_km * np.sin(th), "w--", lw=1.2, label="10 km circle")
    ax.plot(traj["east_m"] / 1000.0, traj["north_m"] / 1000.0, "r-", lw=1.2, label="ground track")
    ax.plot([0.0], [0.0], "*", color="yellow", mec="k", ms=14, label="target")
    if extent_km is not None:
        ax.set_xlim(extent_km[0], extent_km[1])
        ax.set_ylim(extent_km[2], extent_km[3])
    else:
        ax.set_xlim(-2 * r_km, 2 * r_km)
        ax.set_ylim(-2 * r_km, 2 * r_km)
    ax.set_aspect("equal")
    ax.set_xlabel("east [km]")
    ax.set_ylabel("north [km]")
    ax.set_title("Topography around the landing site")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save(fig, plots_dir, "topo_map")


NAV_COMPONENTS = [
    ("err_px_m", "px_3sigma_m", "x [m]"), ("err_py_m", "py_3sigma_m", "y [m]"),
    ("err_pz_m", "pz_3sigma_m", "z [m]"), ("err_vx_mps", "vx_3sigma_mps", "vx [m/s]"),
    ("err_vy_mps", "vy_3sigma_mps", "vy [m/s]"), ("err_vz_mps", "vz_3sigma_mps", "vz [m/s]"),
]


def nav_estimators(run_dir):
    """(flying, baseline) estimator names from summary.json's nav block."""
    flying, baseline = "filter", "baseline"
    path = os.path.join(run_dir, "summary.json")
    try:
        with open(path) as f:
            nav = json.load(f).get("nav") or {}
        flying = nav.get("estimator", flying)
        baseline = (nav.get("baseline") or {}).get("estimator", baseline)
    except (OSError, ValueError, AttributeError):
        pass
    return flying, baseline


def read_nav_estimate(path):
    required = ["t_s", "valid"] + [c for e, s, _ in NAV_COMPONENTS for c in (e, s)]
    est = read_csv(path, required, text_columns=("phase",))
    valid = est["valid"] > 0.5
    if not np.any(valid) or not np.any(est["px_3sigma_m"][valid] > 0):
        return None, None
    return est, valid


def plot_nav_errors(run_dir, events, plots_dir):
    """nav/estimate.csv (the flying estimator) and, when the run has one,
    nav/baseline_estimate.csv (nav.baseline) on the same axes: each error
    component with its +-3 sigma band."""
    path = os.path.join(run_dir, "nav", "estimate.csv")
    if not os.path.exists(path):
        return
    est, valid = read_nav_estimate(path)
    if est is None:
        return  # no covariance: perfect navigation
    flying, baseline_name = nav_estimators(run_dir)
    series = [(flying, est, valid, "C0")]
    base_path = os.path.join(run_dir, "nav", "baseline_estimate.csv")
    if os.path.exists(base_path):
        base, base_valid = read_nav_estimate(base_path)
        if base is not None:
            series.append((baseline_name, base, base_valid, "C3"))
    # From a minute before PDI (the powered descent) when there is one.
    t0 = est["t_s"][valid][0]
    for name, t in events:
        if name == "pdi":
            t0 = max(t0, t - 60.0)
    t_end = est["t_s"][valid][-1]
    fig, axes = plt.subplots(3, 2, figsize=(11, 9), sharex=True)
    for k, (e, s, label) in enumerate(NAV_COMPONENTS):
        ax = axes[k % 3][k // 3]
        for j, (name, data, ok, color) in enumerate(series):
            keep = ok & (data["t_s"] >= t0)
            t = data["t_s"][keep]
            if j == 0:  # the flying estimator: a band; the baseline: dashed bounds
                ax.fill_between(t, -data[s][keep], data[s][keep], color=color, alpha=0.2,
                                label="%s +-3 sigma" % name)
            else:
                ax.plot(t, data[s][keep], color=color, lw=0.8, ls="--",
                        label="%s +-3 sigma" % name)
                ax.plot(t, -data[s][keep], color=color, lw=0.8, ls="--")
            ax.plot(t, data[e][keep], color=color, lw=0.8, label="%s error" % name)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        mark_events(ax, events, t0, t_end, label=(k % 3 == 0))
        if k == 0:
            ax.legend(loc="lower left", fontsize=7)
    for ax in axes[2]:
        ax.set_xlabel("t [s]")
    title = "Navigation error (estimate minus truth, in M) and its 3-sigma bounds"
    if len(series) > 1:
        title += ": %s (flying) and %s (baseline, same measurements)" % (flying, baseline_name)
    fig.suptitle(title)
    fig.tight_layout()
    save(fig, plots_dir, "nav_errors")


TRN_COLUMNS = [
    "t_s", "status", "method", "fix_e_m", "fix_n_m", "fix_u_m", "truth_e_m", "truth_n_m",
    "truth_u_m", "sigma_e_m", "sigma_n_m", "sigma_u_m", "inliers", "score", "runtime_ms",
]


def plot_trn(run_dir, events, plots_dir):
    """sensors/trn.csv (when present): fix error with its 3 sigma, availability, inliers."""
    path = os.path.join(run_dir, "sensors", "trn.csv")
    if not os.path.exists(path):
        return
    r = read_csv(path, TRN_COLUMNS, text_columns=("status", "method"))
    t = r["t_s"]
    # outside_prior: a published fix beyond the prior's 3 sigma, for the filter to judge.
    ok = np.array([s in ("ok", "outside_prior") for s in r["status"]], dtype=bool)
    outside = np.array([s == "outside_prior" for s in r["status"]], dtype=bool)
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    for comp, color in (("e", "tab:blue"), ("n", "tab:orange"), ("u", "tab:green")):
        err = r["fix_%s_m" % comp] - r["truth_%s_m" % comp]
        sig = r["sigma_%s_m" % comp]
        ax.plot(t[ok], err[ok], "o-", color=color, ms=3, label="%s error" % comp.upper())
        ax.fill_between(t[ok], -3 * sig[ok], 3 * sig[ok], color=color, alpha=0.12)
        if outside.any():
            ax.plot(t[outside], err[outside], "s", mfc="none", color=color, ms=6)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("fix - truth [m] (band: 3 sigma)")
    ax.set_title("TRN: camera position fix error in L")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[1]
    n = np.arange(1, len(t) + 1)
    ax.step(t, 100.0 * np.cumsum(ok) / n, where="post", label="valid fixes so far")
    ax.plot(t[~ok], np.full((~ok).sum(), 100.0), "rx", label="failed")
    if outside.any():
        ax.plot(t[outside], np.full(outside.sum(), 100.0), "ks", mfc="none",
                label="outside the prior (published)")
    ax.set_ylim(0, 105)
    ax.set_ylabel("availability [%]")
    ax.legend(loc="lower left", fontsize=8)
    ax = axes[2]
    ax.plot(t, r["inliers"], "o-", ms=3)
    ax.set_ylabel("inliers")
    ax.set_xlabel("t [s]")
    if len(t):
        for a in axes:
            mark_events(a, events, t.min(), t.max(), label=(a is axes[0]))
    save(fig, plots_dir, "trn")


def main():
    if len(sys.argv) != 2:
        fail("usage: report_plots.py RUN_DIR")
    run_dir = sys.argv[1]
    traj_path = os.path.join(run_dir, "trajectory.csv")
    if not os.path.exists(traj_path):
        fail("%s: no trajectory.csv (not a trnsim run directory?)" % run_dir)
    traj = read_csv(traj_path, TRAJECTORY_COLUMNS, text_columns=("phase",))
    events = read_events(run_dir)
    plots_dir = os.path.join(run_dir, "plots")
    os.makedirs(plots_dir, exist_ok=True)
    plot_altitude(traj, events, plots_dir)
    plot_altimeter(run_dir, events, plots_dir)
    plot_velocimeter(run_dir, events, plots_dir)
    plot_topo_map(run_dir, traj, plots_dir)
    plot_nav_errors(run_dir, events, plots_dir)
    plot_trn(run_dir, events, plots_dir)


if __name__ == "__main__":
    main()
