"""python -m psph.plot writes the pictures of a run."""
import os

from test_io import serial_run  # noqa: F401  (module-scoped run fixture)

from psph import plot


def test_plot_writes_pngs(serial_run, tmp_path):  # noqa: F811
    assert plot.main([str(serial_run), "--outdir", str(tmp_path), "--snapshots", "-1"]) == 0
    names = sorted(os.listdir(tmp_path))
    assert any(n.endswith("-energy.png") for n in names)
    assert any(n.endswith("-forces.png") for n in names)
    assert sum(n.endswith("-speed.png") for n in names) == 1
    assert sum(n.endswith("-pressure.png") for n in names) == 1
    for n in names:
        assert (tmp_path / n).read_bytes()[:4] == b"\x89PNG"
    assert plot.main([str(tmp_path / "missing.h5")]) == 2


def test_movie_writes_a_gif_without_ffmpeg(serial_run, tmp_path, monkeypatch):  # noqa: F811
    import shutil
    import h5py
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert plot.main([str(serial_run), "--movie", str(tmp_path / "m.mp4")]) == 0
    gif = tmp_path / "m.gif"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    from PIL import Image
    with h5py.File(serial_run, "r") as f:
        n = len(f["snapshots"])
    with Image.open(gif) as im:
        assert im.n_frames == n


def test_movie_writes_an_mp4_through_ffmpeg(serial_run, tmp_path):  # noqa: F811
    import shutil
    import pytest
    if shutil.which("ffmpeg") is None:
        pytest.skip("ffmpeg is not installed (scripts/setup.sh installs it)")
    assert plot.main([str(serial_run), "--movie", str(tmp_path / "m.mp4")]) == 0
    data = (tmp_path / "m.mp4").read_bytes()
    assert data[4:8] == b"ftyp" and len(data) > 1000


def test_lab_frame_turns_gravity_down():
    import numpy as np
    th = np.radians(30.0)
    g_scene = np.array([[np.sin(th), -np.cos(th)]])
    assert np.allclose(plot.lab_frame(g_scene, 30.0), [[0.0, -1.0]])
    # the floor slopes down towards +x
    assert plot.lab_frame(np.array([[1.0, 0.0]]), 30.0)[0, 1] < 0


def test_colour_range_ignores_outliers():
    import numpy as np
    v = np.concatenate([np.linspace(0, 1, 1000), [1e6]])
    lo, hi = plot.colour_range(v)
    assert lo < 0.02 and hi < 1.0
