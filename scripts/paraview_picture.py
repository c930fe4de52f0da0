"""The README's "Viewing in ParaView" picture: a run's XDMF file read by vtkXdmfReader (the
``vtk`` wheel, ParaView's reader), drawn with matplotlib.

    .venv/bin/python scripts/paraview_picture.py RUN.xdmf [--tb 1.0] [--out PNG]

It reads the two blocks of the time step nearest ``--tb`` as ParaView would, colours the
grains by the vertical stress sigma_yy of the ``stress`` tensor and draws their ``velocity``
vectors (every few grains), the boundary particles in grey.
"""
from __future__ import annotations

import argparse
import os

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def read_step(xdmf: str, tb: float):
    """The ``granular`` and ``boundary`` blocks of the time step nearest ``tb``, as dicts of
    numpy arrays (``points`` and every point array), and that step's t_b."""
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as SDDP
    from vtkmodules.vtkIOXdmf2 import vtkXdmfReader
    reader = vtkXdmfReader()
    reader.SetFileName(xdmf)
    reader.UpdateInformation()
    times = np.array(reader.GetOutputInformation(0).Get(SDDP.TIME_STEPS()))
    best, got = None, None
    for t in times:
        reader.UpdateTimeStep(t)
        out = reader.GetOutputDataObject(0)
        first = out.GetBlock(0).GetFieldData().GetArray("tb").GetValue(0)
        if best is None or abs(first - tb) < abs(best - tb):
            best = first
            got = {}
            for k in range(out.GetNumberOfBlocks()):
                b = out.GetBlock(k)
                pd = b.GetPointData()
                name = out.GetMetaData(k).Get(out.NAME()).split("[")[0]
                got[name] = {"points": vtk_to_numpy(b.GetPoints().GetData()).copy(),
                             **{pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i)).copy()
                                for i in range(pd.GetNumberOfArrays())}}
    return got, best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("xdmf")
    ap.add_argument("--tb", type=float, default=1.0)
    ap.add_argument("--out", default=os.path.join(ROOT, "docs", "figures", "paraview_default.png"))
    args = ap.parse_args(argv)
    blocks, tb = read_step(args.xdmf, args.tb)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    g, b = blocks["granular"], blocks["boundary"]
    syy = g["stress"].reshape(-1, 3, 3)[:, 1, 1]
    lo, hi = np.percentile(syy, [1, 99])
    fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
    ax.scatter(b["points"][:, 0], b["points"][:, 1], s=2, c="0.6", marker="s")
    sc = ax.scatter(g["points"][:, 0], g["points"][:, 1], s=4, c=syy, cmap="viridis",
                    vmin=lo, vmax=min(hi, 0.0))
    every = max(1, len(syy) // 150)
    v = g["velocity"][::every]
    ax.quiver(g["points"][::every, 0], g["points"][::every, 1], v[:, 0], v[:, 1],
              color="k", scale=6, width=0.002)
    fig.colorbar(sc, ax=ax, label="σ_yy (Pa), from the stress tensor", shrink=0.8)
    lo_x, hi_x = g["points"][:, 0].min(), g["points"][:, 0].max()
    top = g["points"][:, 1].max()
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
           xlim=(lo_x - 0.01, hi_x + 0.03), ylim=(-0.006, top + 0.008),
           title=f"read by vtkXdmfReader: t_b = {tb:.2f}, σ_yy and velocity")
    fig.savefig(args.out, dpi=110)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
