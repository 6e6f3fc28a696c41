"""wormcrawl.read: any supported file to NumPy arrays, without copies, errors as exceptions."""
import gc

import numpy as np
import pytest

import wormcrawl as wc
from conftest import FIXTURES, shared, track_worm, write_csv


def test_csv_round_trip_exact(tmp_path):
    x, y, t = track_worm(nframes=40)
    x[5] = np.nan                                  # a frame without a skeleton
    y[5] = np.nan
    write_csv(tmp_path / "w.csv", x, y, t)
    rec = wc.read(tmp_path / "w.csv")
    assert rec.format == "csv" and len(rec) == 1
    w = rec.worms[0]
    assert (w.nframes, w.npts) == (40, 49)
    assert w.x.dtype == np.float64 and w.x.shape == (40, 49) and w.t.shape == (40,)
    np.testing.assert_array_equal(w.t, t)          # repr() round-trips doubles exactly
    np.testing.assert_array_equal(w.x, x)          # NaN rows compare equal too
    np.testing.assert_array_equal(w.y, y)
    assert w.holds == "skeleton" and not w.posture_only
    assert abs(w.fps - 30.0) < 1e-9


def test_frames_and_worm_selection(tmp_path):
    x, y, t = track_worm(nframes=40)
    write_csv(tmp_path / "w.csv", x, y, t)
    assert wc.read(tmp_path / "w.csv", frames=7).worms[0].nframes == 7
    with pytest.raises(wc.Error) as e:
        wc.read(tmp_path / "w.csv", worm="9")
    assert "w.csv" in str(e.value)
    rec = wc.read(tmp_path / "w.csv")
    assert rec["1"] is rec.worms[0] and rec.ids == ["1"]
    with pytest.raises(KeyError, match="ids: 1"):
        rec["nope"]


def test_wcon_chunks_in_a_zip():
    rec = wc.read(FIXTURES / "wcon" / "chunks.wcon.zip")
    assert rec.format == "wcon" and rec.chunks >= 1
    for w in rec.worms:
        assert w.t.ndim == 1 and w.x.shape == (w.t.size, w.npts)
        assert np.all(np.diff(w.t) > 0)


def test_metadata_and_units():
    rec = wc.read(FIXTURES / "render" / "tiny.wcon")
    assert isinstance(rec.metadata, dict)
    assert rec.t_to_s > 0 and rec.xy_to_um > 0
    assert "tiny.wcon" in repr(rec)


def test_arrays_are_views_that_outlive_the_recording():
    rec = wc.read(FIXTURES / "render" / "tiny.wcon")
    w = rec.worms[0]
    # no copies: every array is a view of the reader's memory, one owner for all of them
    for a in (w.t, w.x, w.y):
        assert not a.flags.owndata
    assert w.x.base is w.t.base is w.y.base
    expect = w.x.copy()
    x = w.x
    del rec, w
    gc.collect()
    np.testing.assert_array_equal(x, expect)      # still valid (ASan build: no use after free)


def test_errors_carry_the_library_message(tmp_path):
    with pytest.raises(wc.Error) as e:
        wc.read(tmp_path / "missing.wcon")
    assert "missing.wcon" in str(e.value) and e.value.code == wc.EOPEN == -2   # base/base.h
    assert e.value.name == "EOPEN"
    bad = tmp_path / "bad.wcon"
    bad.write_text('{"units": {"t": "s", "x": "um", "y": "um"}, "data": [{"id": "1", "t": [0, 1], "x": [[1]]}]}')
    with pytest.raises(wc.Error) as e:
        wc.read(bad)
    msg = str(e.value)
    assert msg.startswith(str(bad)) and "\n" not in msg and e.value.code < 0
    with pytest.raises(TypeError):
        wc.read(42)


def test_real_recordings_read_as_the_cli_reports():
    """Worm Tracker 2 .mat: 49-point skeletons in um at the file's frame rate."""
    rec = wc.read(shared("wt2/CB4853_short_features.mat"))
    w = rec.worms[0]
    assert rec.format == "wt2-mat" and rec.strain
    assert w.npts == 49 and w.nframes > 400 and 20 < w.fps < 40
    assert 500 < w.length_um < 1500                 # an adult worm, um
    good = ~np.isnan(w.x).any(axis=1)
    seg = np.hypot(np.diff(w.x[good], axis=1), np.diff(w.y[good], axis=1)).sum(axis=1)
    assert abs(np.median(seg) / w.length_um - 1) < 0.15   # skeleton length = body length


def test_calibration_overrides(tmp_path):
    x, y, t = track_worm(nframes=40)
    write_csv(tmp_path / "w.csv", x, y, t)
    w = wc.read(tmp_path / "w.csv", fps=60).worms[0]         # 30 fps file read as 60 fps
    np.testing.assert_allclose(w.t, t / 2, rtol=0, atol=1e-12)
    assert w.fps == 60.0
    np.testing.assert_array_equal(w.x, x)
    with pytest.raises(wc.Error, match="--um-per-px") as e:  # a CSV in um has no pixels
        wc.read(tmp_path / "w.csv", um_per_px=2.0)
    assert e.value.code == wc.EARG
    assert len(wc.read(tmp_path / "w.csv", min_frames=40)) == 1
    with pytest.raises(wc.Error, match="--min-frames"):
        wc.read(tmp_path / "w.csv", min_frames=41)
