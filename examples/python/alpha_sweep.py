#!/usr/bin/env python3
"""Submit a small sweep, wait for it, read its table, one child's results, series and spectrum
into pandas DataFrames, and draw alpha(T) with matplotlib (docs/python.md).

    python3 examples/python/alpha_sweep.py [--server URL] [--request FILE] [--out DIR]

Writes DIR/alpha.png and DIR/summary.json (each DataFrame's shape and columns).
"""
import argparse
import json
import os
import sys

import matplotlib

if not os.environ.get("DISPLAY"):
    matplotlib.use("Agg")  # no screen: draw to the file only
import matplotlib.pyplot as plt

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import sandpile_api as sp  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
TINY = os.path.join(HERE, "..", "..", "api", "examples", "sweep-tiny.json")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server", help="default $SANDPILE_SERVER, else http://127.0.0.1:8080")
    ap.add_argument("--request", default=TINY, help="the sweep request (default api/examples/sweep-tiny.json)")
    ap.add_argument("--out", default=".", help="folder for alpha.png and summary.json")
    ap.add_argument("--timeout", type=float, default=1800, help="seconds to wait for the sweep")
    args = ap.parse_args()
    server = sp.Server(args.server)
    with open(args.request) as f:
        request = json.load(f)

    # Dry run first: what it costs before anything is queued.
    plan = server.submit_sweep(request, dry_run=True)
    est = plan["estimate"]
    print(f"{plan['children']} jobs, about {est['cpu_hours']:.3g} CPU-h, {est['wall_seconds']:.0f} s on the server")

    sweep = server.submit_sweep(request)
    status = server.wait_sweep(sweep["sweepID"], timeout=args.timeout)
    if status["status"] != "successful":
        sys.exit(f"sweep {sweep['sweepID']} ended {status['status']}: {status['counts']}")

    # The pooled table: one row per grid point, the axis as a column.
    table = server.sweep_table(sweep["sweepID"])
    # One child: results.json flattened (alpha.value, T_a, contact.dt_stable, ...),
    # its series and its spectrum.
    child = server.sweep_children(sweep["sweepID"])[0]["jobID"]
    results = server.results(child)
    series = server.series(child, ["t", "x_top", "k_l", "k_r"])
    spectrum = server.spectrum(child)
    print(table[["scene.feed.interval", "alpha", "alpha_stderr", "T_a"]].to_string(index=False))
    print(f"child {child}: alpha = {results['alpha.value'].iloc[0]:.3f} +- {results['alpha.stderr'].iloc[0]:.3f}")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.errorbar(table["scene.feed.interval"], table["alpha"], yerr=table["alpha_stderr"], marker="o", capsize=3)
    ax.set_xscale("log")
    ax.set_xlabel("T [sqrt(d/g)]")
    ax.set_ylabel("alpha (S(f) ~ f^alpha of x_top)")
    ax.set_title(f"sweep {sweep['sweepID']}")
    fig.tight_layout()
    os.makedirs(args.out, exist_ok=True)
    png = os.path.join(args.out, "alpha.png")
    fig.savefig(png, dpi=100)
    print("wrote", png)

    frames = {"table": table, "results": results, "series": series, "spectrum": spectrum}
    summary = {name: {"shape": list(df.shape), "columns": list(df.columns)} for name, df in frames.items()}
    summary["sweepID"] = sweep["sweepID"]
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)


if __name__ == "__main__":
    try:
        main()
    except sp.SandpileError as e:
        sys.exit(f"alpha_sweep: {e}")
