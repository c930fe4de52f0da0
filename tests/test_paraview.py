"""ParaView's reader, vtkXdmfReader from the vtk wheel, reads a run's XDMF file: the velocity
as a 3-vector, the stress as a tensor, the times in seconds and two grids a snapshot."""
import h5py
import numpy as np
import pytest

from test_io import serial_run  # noqa: F401  (module-scoped run fixture)

vtk_xdmf = pytest.importorskip(
    "vtkmodules.vtkIOXdmf2",
    reason="the vtk wheel is not installed (scripts/setup.sh installs it; pip install vtk)")


def read_all(xdmf):
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import vtkStreamingDemandDrivenPipeline as SDDP
    reader = vtk_xdmf.vtkXdmfReader()
    reader.SetFileName(xdmf)
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(SDDP.TIME_STEPS())
    steps = []
    for t in times:
        reader.UpdateTimeStep(t)
        out = reader.GetOutputDataObject(0)
        blocks = {}
        for k in range(out.GetNumberOfBlocks()):
            b = out.GetBlock(k)
            name = out.GetMetaData(k).Get(out.NAME()).split("[")[0]
            pd, fd = b.GetPointData(), b.GetFieldData()
            blocks[name] = {
                "points": vtk_to_numpy(b.GetPoints().GetData()),
                "vectors": pd.GetVectors().GetName(), "tensors": pd.GetTensors().GetName(),
                **{pd.GetArrayName(i): vtk_to_numpy(pd.GetArray(i))
                   for i in range(pd.GetNumberOfArrays())},
                **{fd.GetArrayName(i): fd.GetArray(i).GetValue(0)
                   for i in range(fd.GetNumberOfArrays())}}
        steps.append(blocks)
    return np.array(times), steps


def test_vtk_reads_vectors_tensors_times_and_two_grids(serial_run):  # noqa: F811
    times, steps = read_all(str(serial_run).replace(".h5", ".xdmf"))
    with h5py.File(serial_run, "r") as f:
        names = sorted(f["snapshots"])
        want_t = [f["snapshots"][n].attrs["time"] for n in names]
        want_tb = [f["snapshots"][n].attrs["tb"] for n in names]
        last = f["snapshots"][names[-1]]
        ng = int(last.attrs["n_granular"])
        x, v, p, s = (last[k][:] for k in ("x", "v", "p", "s"))
    # the times are seconds (t_b rides along as a grid value)
    assert np.allclose(times, want_t) and times[-1] < want_tb[-1]
    for blocks, tb in zip(steps, want_tb):
        assert set(blocks) == {"granular", "boundary"}
        assert blocks["granular"]["tb"] == pytest.approx(tb)
    g, b = steps[-1]["granular"], steps[-1]["boundary"]
    assert len(g["points"]) == ng and len(b["points"]) == len(x) - ng
    assert (g["kind"] == 0).all() and (b["kind"] == 1).all()
    assert g["vectors"] == "velocity" and g["velocity"].shape == (ng, 3)
    assert np.array_equal(g["velocity"][:, :2], v[:ng]) and (g["velocity"][:, 2] == 0).all()
    assert np.array_equal(g["points"][:, :2], x[:ng])
    assert g["tensors"] == "stress" and g["stress"].shape == (ng, 9)
    sig = g["stress"].reshape(-1, 3, 3)
    assert np.allclose(sig[:, 0, 0], s[:ng, 0] - p[:ng]) and np.allclose(sig[:, 2, 2], -p[:ng])
    assert np.array_equal(sig[:, 0, 1], sig[:, 1, 0])
    # a column under gravity: compression on the vertical, sigma_yy < 0 on average
    assert sig[:, 1, 1].mean() < 0
