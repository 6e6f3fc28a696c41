"""wormcrawl.convert and wormcrawl.write: the files `wormcrawl convert` writes, from files or
from arrays in memory, read back to the same numbers."""
import os
import subprocess

import numpy as np
import pytest

import wormcrawl as wc
from conftest import FIXTURES, track_worm, wave_worm, write_csv


def test_write_arrays_and_read_them_back(tmp_path):
    x, y, t = wave_worm(nframes=50)
    x[7] = np.nan
    y[7] = np.nan
    w = wc.Worm(x, y, t, id="12")
    for name, tol in (("w.wcon", 0), ("w.csv", 0), ("w.hdf5", 1e-6)):
        wc.write(w, tmp_path / name, strain="N2" if name != "w.csv" else None)
        r = wc.read(tmp_path / name)
        g = r.worms[0]
        np.testing.assert_allclose(g.x, x, rtol=tol, atol=0)
        np.testing.assert_allclose(g.y, y, rtol=tol, atol=tol * 1e3)
        np.testing.assert_allclose(g.t, t, rtol=1e-12, atol=1e-12)
        if name != "w.csv":
            assert r.strain == "N2" and g.id == "12"


def test_write_many_worms_and_metadata(tmp_path):
    a = wc.Worm(*track_worm(nframes=20), id="a")
    b = wc.Worm(*wave_worm(nframes=30), id="b")
    wc.write([a, b], tmp_path / "two.wcon", metadata={"lab": {"location": "here"}})
    r = wc.read(tmp_path / "two.wcon")
    assert r.ids == ["a", "b"] and r.metadata["lab"] == {"location": "here"}
    np.testing.assert_array_equal(r["b"].x, b.x)
    with pytest.raises(ValueError, match="one worm"):
        wc.write([a, b], tmp_path / "two.csv")
    assert not os.path.exists(tmp_path / "two.csv")
    with pytest.raises(ValueError, match="format"):
        wc.write(a, tmp_path / "a.txt")


def test_convert_is_the_cli(tmp_path):
    cli = os.environ.get("WC_CLI")
    if not cli:
        pytest.skip("SKIP: WC_CLI (the wormcrawl binary) not set")
    src = tmp_path / "in.csv"
    write_csv(src, *wave_worm(nframes=60))
    st = wc.convert(src, tmp_path / "py.wcon", start=0.5, end=1.5)
    assert st == {"worms": 1, "frames": 31, "format": "wcon"}
    subprocess.run([cli, "convert", str(src), "-o", str(tmp_path / "cli.wcon"), "--from", "0.5", "--to", "1.5",
                    "-q"], check=True)
    assert (tmp_path / "py.wcon").read_bytes() == (tmp_path / "cli.wcon").read_bytes()
    with pytest.raises(wc.Error) as e:
        wc.convert(src, tmp_path / "x.wcon", start=5)
    assert e.value.name == "EVALUE" and "no frame between" in str(e.value)
    assert not os.path.exists(tmp_path / "x.wcon")


def test_a_simulation_as_wcon(tmp_path):
    s = wc.simulate("forward", seconds=1)
    wc.write(s, tmp_path / "sim.wcon")
    r = wc.read(tmp_path / "sim.wcon")
    np.testing.assert_array_equal(r.worms[0].x, s.x)
    assert abs(r.worms[0].fps - 30) < 1e-9


def test_tierpsy_file_of_a_recording(tmp_path):
    tiny = wc.read(FIXTURES / "render" / "tiny.wcon")
    wc.convert(FIXTURES / "render" / "tiny.wcon", tmp_path / "t.hdf5")
    h = wc.read(tmp_path / "t.hdf5")
    assert h.format == "tierpsy-featuresN"
    np.testing.assert_allclose(h.worms[0].x, tiny.worms[0].x, rtol=1e-6)
