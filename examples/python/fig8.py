"""The paper's Fig. 8 from Python: the platform's speed against the drive's frequency
(F = 100 N) and against its amplitude (omega = 50 rad/s), with the paper's Tables 1 and 2 as
points. The same curves as `vibrobot reproduce` (fig8a_omega.png, fig8b_force.png).

    pip install ./python matplotlib pandas
    python examples/python/fig8.py [--points 201] [--out fig8.png]

Each curve is one `vibrobot.sweep` (5 s per point, the paper's input data otherwise).
"""

import argparse
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import vibrobot  # noqa: E402

# The paper's Table 1 (F = 100 N) and Table 2 (omega = 50 rad/s): speed in m/s.
TABLE1 = {10: 0.0, 20: 0.0, 30: 0.05, 40: 0.06, 50: 0.08, 60: 0.04}
TABLE2 = {50: 0.0, 100: 0.08, 150: 0.12, 200: 0.15, 250: 0.17, 300: 0.18}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=201, help="points per curve")
    parser.add_argument("--out", default="fig8.png", help="figure file (PNG, SVG, PDF)")
    args = parser.parse_args()

    started = time.perf_counter()
    by_omega = vibrobot.sweep({"omega": np.linspace(10, 60, args.points)}, F=100)
    by_force = vibrobot.sweep({"F": np.linspace(50, 300, args.points)}, omega=50)
    print(f"{2 * args.points} runs in {time.perf_counter() - started:.2f} s")

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    for ax, table, key, paper, label, fixed in (
        (a, by_omega, "omega", TABLE1, "excitation frequency ω, rad/s", "F = 100 N"),
        (b, by_force, "F", TABLE2, "excitation amplitude F, N", "ω = 50 rad/s"),
    ):
        ax.plot(table[key], table["mean_speed"], label="mean speed over 5 s")
        ax.plot(table[key], table["steady_speed"], label="steady speed (last half)")
        ax.plot(list(paper), list(paper.values()), "o", color="k", label="paper's table")
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set_xlabel(label)
        ax.set_ylabel("platform speed, m/s")
        ax.set_title(f"Fig. 8{'a' if key == 'omega' else 'b'}: platform speed, {fixed}")
        ax.legend()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
