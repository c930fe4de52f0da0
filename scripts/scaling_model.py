"""The cost model of one step on vertical strips (docs/scaling.md): its predictions of strong and
weak scaling, and where strips stop paying.

Usage: .venv/bin/python scripts/scaling_model.py [--t-owned 1.21e-7] [--ghost-cost 0.55]
           [--latency 5e-6] [--bandwidth 4.5e9] [--reduce 3.5e-6] [--aspect 4]

A rank owning n = N/P particles of a deposit L_x long and H = L_x/aspect high (hexagonal
lattice, area 0.866 d^2 a particle, h = 1.1 d, skin 0.3 d) holds G ghosts, those within the
halo w = 3h + skin = 3.6 d of its two seams: G = 2 w H / (0.866 d^2) on an interior strip.  Its
step costs

    T = t_o n + c_g t_o G + 2 (alpha + 64 G/2 / beta) + alpha_r log2 P

(compute of owned and ghost particles; two halo messages of 8 doubles a ghost; the step's one
reduction).  The list rebuilds (every ~100 steps: an Alltoall of P counts and the migration)
add alpha P / 100.  Efficiency E = T(1) / (P T(P)).  The defaults are the fit of
docs/scaling.md to the measured runs of this machine.
"""
import argparse
import math

#: halo width in d: 3h + skin with h = 1.1 d and a skin of 0.3 d
W_D = 3 * 1.1 + 0.3
#: bytes a ghost carries each step (x, v, rho, s: 8 doubles)
GHOST_BYTES = 64.0


def geometry(n_total, aspect):
    """(L_x/d, H/d) of a deposit aspect times as long as high holding n_total particles."""
    area = n_total * 0.866
    lx = math.sqrt(area * aspect)
    return lx, lx / aspect


def step_time(n_total, p, a, aspect=None):
    """Seconds of one step on p strips (the slowest, interior strip) of a deposit ``aspect``
    (default ``a.aspect``) times as long as high."""
    lx, hd = geometry(n_total, aspect or a.aspect)
    n = n_total / p
    seams = 0 if p == 1 else (1 if p == 2 else 2)
    ghosts = seams * W_D * hd / 0.866
    comm = 0.0 if p == 1 else 2 * (a.latency + GHOST_BYTES * ghosts / 2 / a.bandwidth) \
        + a.reduce * math.log2(p) + a.latency * p / 100.0
    return a.t_owned * n + a.ghost_cost * a.t_owned * ghosts + comm, ghosts / n, lx / p


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--t-owned", type=float, default=1.21e-7)
    ap.add_argument("--ghost-cost", type=float, default=0.55)
    ap.add_argument("--latency", type=float, default=5e-6)
    ap.add_argument("--bandwidth", type=float, default=4.5e9)
    ap.add_argument("--reduce", type=float, default=3.5e-6)
    ap.add_argument("--aspect", type=float, default=4.0)
    a = ap.parse_args()
    ranks = [1, 2, 4, 16, 64, 256, 1024]
    print("Strong scaling: efficiency (ghosts per owned particle); '-' where a strip would be "
          "narrower than the halo")
    print("| N | " + " | ".join(f"P = {p}" for p in ranks) + " | strip limit L_x / w |")
    print("|---" * (len(ranks) + 2) + "|")
    for n_total in (1e6, 1e7, 1e8):
        t1 = step_time(n_total, 1, a)[0]
        cells = []
        lx, _ = geometry(n_total, a.aspect)
        for p in ranks:
            t, g, width = step_time(n_total, p, a)
            cells.append("-" if width < W_D else f"{t1 / (p * t):.2f} ({g:.2f})")
        print(f"| {n_total:.0e} | " + " | ".join(cells) + f" | {lx / W_D:.0f} |")
    print()
    print("Weak scaling, 1e5 particles a rank: the domain lengthened in x (H fixed), or grown "
          "in both directions (aspect fixed)")
    print("| P | " + " | ".join(str(p) for p in ranks) + " |")
    print("|---" * (len(ranks) + 1) + "|")
    for label, grow_x in (("x only", True), ("both", False)):
        cells = []
        n1 = 1e5
        t1 = step_time(n1, 1, a)[0]
        for p in ranks:
            # the same H and a p times longer domain, or the same aspect
            t = step_time(n1 * p, p, a, a.aspect * p if grow_x else None)[0]
            cells.append(f"{t1 / t:.2f}")
        print(f"| {label} | " + " | ".join(cells) + " |")
    print()
    print(f"Strips hold fewer ghosts than square blocks while P < 4 L_x / H = "
          f"{4 * a.aspect:.0f} (ghost volume 2 w P / L_x against 4 w / sqrt(L_x H / P)).")


if __name__ == "__main__":
    main()
