#!/usr/bin/python3
"""Plots like the paper's Fig. 8 from the CSVs of softwalk-log-export.

  (a, b)  ZMP and COM along x and y: reference, measured, control ZMP, support area shaded
  (c)     vertical ground reaction force of each foot, measured vs reference
  (d, e)  CoP under each foot along x and y (world), measured vs reference
  (f, g)  CoP under the left and the right foot in its sole frame (from the sole centre)

Also zmp_lag.png: the online estimate of the ZMP lag per axis (faded where it is not
confident) and the T_p the ZMP-COM gains were designed for (fixed, or adapted online).

Writes fig8.png (all panels) and one PNG per panel into --out. Reads only CSVs: the
binary log is checked and decoded by softwalk-log-export (run by the softwalk-plot
launcher). Exit codes: 0 written, 2 bad input (missing or malformed CSV).
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

EXIT_BAD_INPUT = 2
SIDES = ("left", "right")
SIDE_COLOURS = {"left": "tab:blue", "right": "tab:orange"}
SWING = 0  # stabilizer_t.SOLE_SWING


class BadInput(Exception):
    pass


def read_csv(path):
    """Columns of a softwalk CSV by field name (the "[unit]" suffix removed)."""
    if not os.path.isfile(path):
        raise BadInput(f"{path}: missing (was the log exported?)")
    with open(path, newline="") as f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise BadInput(f"{path}: empty file") from None
        rows = list(reader)
    if not rows:
        raise BadInput(f"{path}: no data rows")
    try:
        data = np.array(rows, dtype=float)
    except ValueError as e:
        raise BadInput(f"{path}: not numeric CSV ({e})") from None
    if data.ndim != 2 or data.shape[1] != len(header):
        raise BadInput(f"{path}: rows and header differ in length")
    return {name.split("[", 1)[0]: data[:, i] for i, name in enumerate(header)}


def column(table, name, path):
    if name not in table:
        raise BadInput(f"{path}: no column '{name}'")
    return table[name]


def read_metadata(path):
    meta = {}
    if os.path.isfile(path):
        with open(path) as f:
            for line in f:
                if line.startswith(" ") or ":" not in line:
                    continue
                key, value = line.split(":", 1)
                meta[key.strip()] = value.strip()
    return meta


def masked(values, mask):
    out = np.array(values, dtype=float)
    out[~mask] = np.nan
    return out


def shade_support(ax, t, lo, hi):
    ax.fill_between(t, lo, hi, step="post", color="0.88", linewidth=0, label="support area")


def finish(ax, ylabel, title, legend_cols=1):
    ax.set_title(title, fontsize=11, loc="left")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, linewidth=0.4, alpha=0.6)
    ax.legend(fontsize=8, ncol=legend_cols, loc="best", framealpha=0.85)


def plot_zmp_com(ax, t, s, axis, path):
    i = {"x": "x", "y": "y"}[axis]
    active = column(s, "active", path) > 0.5
    shade_support(ax, t, column(s, f"support_min_world.{i}", path), column(s, f"support_max_world.{i}", path))
    if active.any():
        ax.plot(t, masked(column(s, f"zmp_control_world.{i}", path), active), color="tab:purple", lw=0.7,
                alpha=0.45, label="ZMP control $P^c_{zmp}$")
    ax.plot(t, masked(column(s, f"zmp_measured_world.{i}", path), column(s, "zmp_measured_valid", path) > 0.5),
            color="tab:red", lw=0.9, alpha=0.8, label="ZMP measured")
    ax.plot(t, column(s, f"zmp_ref_world.{i}", path), "--", color="darkred", lw=1.4, label="ZMP reference")
    ax.plot(t, column(s, f"com_ref_world.{i}", path), "--", color="k", lw=1.2, label="COM reference")
    ax.plot(t, column(s, f"com_measured_world.{i}", path), color="tab:green", lw=1.2, label="COM measured")
    finish(ax, f"{axis} [m]", f"({'a' if axis == 'x' else 'b'}) ZMP and COM along {axis}", legend_cols=2)


def plot_grf(ax, t, s, path):
    active = column(s, "active", path) > 0.5
    for side in SIDES:
        c = SIDE_COLOURS[side]
        ax.plot(t, column(s, f"force_measured_world.{side}.z", path), color=c, lw=1.1, label=f"{side} measured")
        if active.any():
            ax.plot(t, masked(column(s, f"force_ref_world.{side}.z", path), active), "--", color=c, lw=1.2,
                    alpha=0.9, label=f"{side} reference")
    finish(ax, "vertical force $F_z$ [N]", "(c) Vertical ground reaction force of each foot", legend_cols=2)


def foot_masks(s, side, path):
    """Reference: the foot is a support foot. Measured: also loaded (contact detector) with a
    valid CoP; an unloaded foot's CoP is only sensor noise divided by a small force."""
    support = column(s, f"contact_phase.{side}", path) != SWING
    loaded = (column(s, f"contact_detected.{side}", path) > 0.5) & (column(s, f"cop_measured_valid.{side}", path) > 0.5)
    return support, support & loaded


def plot_cop_world(ax, t, s, axis, path, label):
    # References first and lighter: the measurements stay visible on top of them.
    for side in SIDES:
        support, _ = foot_masks(s, side, path)
        ax.plot(t, masked(column(s, f"cop_ref_world.{side}.{axis}", path), support), "--", color="0.3", lw=0.8,
                alpha=0.7, label="reference (both feet)" if side == "left" else None)
    for side in SIDES:
        _, loaded = foot_masks(s, side, path)
        ax.plot(t, masked(column(s, f"cop_measured_world.{side}.{axis}", path), loaded), color=SIDE_COLOURS[side],
                lw=1.0, label=f"{side} measured")
    finish(ax, f"{axis} [m]", f"({label}) CoP under each foot along {axis} (world)", legend_cols=3)


def plot_cop_sole(ax, t, s, side, path, label):
    support, loaded = foot_masks(s, side, path)
    colours = {"x": ("tab:blue", "navy"), "y": ("tab:orange", "saddlebrown")}
    for axis, (_, ref_colour) in colours.items():
        ax.plot(t, masked(column(s, f"wrench_ref_sole.{side}.cop_{axis}", path), support) * 1e3, "--",
                color=ref_colour, lw=0.8, alpha=0.6, label=f"{axis} reference")
    for axis, (colour, _) in colours.items():
        ax.plot(t, masked(column(s, f"wrench_measured_sole.{side}.cop_{axis}", path), loaded) * 1e3, color=colour,
                lw=1.0, label=f"{axis} measured")
    finish(ax, "CoP from sole centre [mm]", f"({label}) CoP under the {side} foot, in its sole frame",
           legend_cols=2)


def plot_zmp_lag(ax, t, s, axis, path):
    """The online lag estimate and the design T_p on one axis, log scale (docs/identification.md)."""
    estimate = column(s, f"zmp_lag_estimate.{axis}", path)
    confident = column(s, f"zmp_lag_confident.{axis}", path) > 0.5
    design = column(s, f"zmp_lag_design.{axis}", path)
    # Before the controller's first tick both read 0, which a log scale cannot show.
    started = (estimate > 0.0) & (design > 0.0)
    estimate, design = masked(estimate, started), masked(design, started)
    confident &= started
    ax.plot(t, masked(estimate, ~confident), color="tab:blue", lw=0.8, alpha=0.3, label="estimate (not confident)")
    ax.plot(t, masked(estimate, confident), color="tab:blue", lw=1.2, label="estimated lag")
    ax.plot(t, design, "--", color="k", lw=1.3, label="design $T_p$ of the gains")
    ax.set_yscale("log")
    finish(ax, "[s]", f"ZMP lag along {axis}", legend_cols=3)


# (file name, grid slot in a 4 x 2 layout, drawing function)
PANELS = [
    ("fig8a_zmp_com_x.png", (0, 0), lambda ax, t, s, p: plot_zmp_com(ax, t, s, "x", p)),
    ("fig8b_zmp_com_y.png", (0, 1), lambda ax, t, s, p: plot_zmp_com(ax, t, s, "y", p)),
    ("fig8c_vertical_force.png", (1, slice(None)), plot_grf),
    ("fig8d_cop_x.png", (2, 0), lambda ax, t, s, p: plot_cop_world(ax, t, s, "x", p, "d")),
    ("fig8e_cop_y.png", (2, 1), lambda ax, t, s, p: plot_cop_world(ax, t, s, "y", p, "e")),
    ("fig8f_cop_left_sole.png", (3, 0), lambda ax, t, s, p: plot_cop_sole(ax, t, s, "left", p, "f")),
    ("fig8g_cop_right_sole.png", (3, 1), lambda ax, t, s, p: plot_cop_sole(ax, t, s, "right", p, "g")),
]


def main(argv):
    parser = argparse.ArgumentParser(
        prog="softwalk_plot.py",
        description="Fig. 8 of the paper (ZMP/COM, vertical forces, CoPs) from the CSVs of softwalk-log-export.",
        epilog="Exit codes: 0 figures written, 2 bad input.")
    parser.add_argument("--csv", required=True, help="directory written by softwalk-log-export --csv")
    parser.add_argument("--out", required=True, help="directory for the PNG files (created if missing)")
    parser.add_argument("--from", dest="t_from", type=float, default=None, help="start time [s] of the plots")
    parser.add_argument("--to", dest="t_to", type=float, default=None, help="end time [s] of the plots")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else EXIT_BAD_INPUT

    try:
        path = os.path.join(args.csv, "stabilizer.csv")
        s = read_csv(path)
        meta = read_metadata(os.path.join(args.csv, "metadata.txt"))
        t = (column(s, "timestamp", path) - column(s, "timestamp", path)[0]) * 1e-6
        keep = np.ones_like(t, dtype=bool)
        if args.t_from is not None:
            keep &= t >= args.t_from
        if args.t_to is not None:
            keep &= t <= args.t_to
        if keep.sum() < 2:
            raise BadInput("fewer than two samples in the requested time window")
        t = t[keep]
        s = {k: v[keep] for k, v in s.items()}
        os.makedirs(args.out, exist_ok=True)

        scenario = meta.get("scenario_name", "")
        suptitle = f"softwalk: {scenario}" if scenario else "softwalk"
        if meta.get("git_hash", "unknown") != "unknown":
            suptitle += f"  ({meta['git_hash'][:10]})"

        fig = plt.figure(figsize=(15, 17), constrained_layout=True)
        grid = fig.add_gridspec(4, 2)
        first = None
        for _, slot, draw in PANELS:
            ax = fig.add_subplot(grid[slot], sharex=first)
            first = first or ax
            draw(ax, t, s, path)
        fig.suptitle(suptitle, fontsize=13)
        fig.savefig(os.path.join(args.out, "fig8.png"), dpi=110)
        plt.close(fig)
        for name, _, draw in PANELS:
            fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
            draw(ax, t, s, path)
            fig.savefig(os.path.join(args.out, name), dpi=110)
            plt.close(fig)
        fig, axes = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True, constrained_layout=True)
        for ax, axis in zip(axes, ("x", "y")):
            plot_zmp_lag(ax, t, s, axis, path)
        fig.suptitle(suptitle, fontsize=11)
        fig.savefig(os.path.join(args.out, "zmp_lag.png"), dpi=110)
        plt.close(fig)
    except BadInput as e:
        print(f"softwalk-plot: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"softwalk-plot: wrote fig8.png, {len(PANELS)} panels and zmp_lag.png to {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
