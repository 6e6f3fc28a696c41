"""wormcrawl.simulate and wormcrawl.render: the CLI's pipelines (scene_run, movie_render) in
memory, with the same numbers and pixels as `wormcrawl run` and `wormcrawl render`."""
import csv
import json
import os
import struct
import subprocess

import numpy as np
import pytest

import wormcrawl as wc
from conftest import FIXTURES, rel
from test_threads_memory import _largest_stall


def _cli():
    cli = os.environ.get("WC_CLI")
    if not cli:
        pytest.skip("SKIP: WC_CLI (the wormcrawl binary) not set")
    return cli


def test_simulation_is_the_cli_run(tmp_path):
    cli = _cli()
    sim = wc.simulate("forward", seconds=3, ratio=10)
    subprocess.run([cli, "run", wc.scene_path("forward"), "-o", str(tmp_path / "run"), "--seconds", "3",
                    "--ratio", "10", "-q"], check=True)
    with open(tmp_path / "run" / "summary.json") as f:
        summ = json.load(f)
    for k, v in sim.summary.items():
        if k in ("wall_seconds", "realtime_factor", "measures_missing"):
            continue
        assert k in summ, k
        if isinstance(v, float) and not np.isfinite(v):
            assert summ[k] is None, k
        elif isinstance(v, float):
            assert rel(v, summ[k]) < 1e-9, k
        else:
            assert v == summ[k], k
    with open(tmp_path / "run" / "path.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == sim.t.size
    for col in ("t_s", "cm_x_um", "cm_y_um", "heading_rad"):
        got = np.array([float(r[col]) for r in rows])
        np.testing.assert_allclose(got, sim.path[col], rtol=1e-9, atol=1e-9)   # %.10g in the CSV
    rec = wc.read(tmp_path / "run" / "worm.wcon")
    np.testing.assert_allclose(rec.worms[0].x, sim.x, rtol=0, atol=1e-3)
    assert sim.settings["drag.ratio"] == 10 and sim.settings["run.duration_s"] == 3


def test_overrides_three_ways_and_determinism():
    a = wc.simulate("forward", seconds=2, ratio=20)
    b = wc.simulate("forward", settings={"run.duration_s": 2, "drag.ratio": 20.0})
    c = wc.simulate(wc.scene_path("forward"), run__duration_s=2, drag__ratio=20)
    for s in (b, c):
        np.testing.assert_array_equal(s.x, a.x)     # same inputs, identical outputs
        np.testing.assert_array_equal(s.path["cm_x_um"], a.path["cm_x_um"])
    assert a.summary["ratio"] == 20 and not a.x.flags.owndata
    d = wc.simulate(seconds=2)                        # every default: forward crawling on agar
    assert d.x.shape[1] == 49 and d.summary["frames"] == d.t.size == 61


def test_simulated_crawler_moves_like_the_theory_and_fits_back():
    """README's validation: slip within a few % of the travelling-sinusoid formula at the
    realised amplitude, and K fitted back from the postures near the simulated K."""
    # the prescribed wave on the stiff body (forward.scene's own gait is proprioceptive and
    # changes with K)
    pin = {"proprio.enabled": 0, "body.stiffness_Nm2": 1e-13, "muscle.max_curvature_per_L": 20}
    for K in (10.0, 40.0):
        s = wc.simulate("forward", ratio=K, settings=pin)
        assert s.summary["mean_speed_um_s"] > 50 and s.summary["wave_direction"] == 1
        assert rel(s.summary["slip"], s.summary["analytic_slip"]) < 0.05, K
        f = wc.fit(s)
        assert not f["diverged"] and rel(f["K"], K) < 0.08, (K, f["K"])


def test_simulate_errors():
    with pytest.raises(wc.Error, match="forward.nope"):
        wc.simulate("forward", forward__nope=1)
    with pytest.raises(wc.Error, match="drag.ratio"):
        wc.simulate("forward", ratio=-3)
    with pytest.raises(TypeError, match="section__key"):
        wc.simulate("forward", frequency=1)
    with pytest.raises(wc.Error, match="bundled scenes: .*forward"):
        wc.simulate("no-such-scene")


def test_gil_is_released_during_a_simulation():
    stall, dur = _largest_stall(lambda: wc.simulate("forward", seconds=10))
    assert stall < 0.5, f"this thread stalled for {stall:.0%} of a {dur:.2f} s simulation"


def _png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", head[16:24])


def test_render_a_frame_like_the_cli(tmp_path):
    cli = _cli()
    tiny = FIXTURES / "render" / "tiny.wcon"
    st = wc.render(tiny, tmp_path / "a.png", size=(320, 240))
    assert st["frames"] == 1 and _png_size(tmp_path / "a.png") == (320, 240)
    wc.render(wc.read(tiny), tmp_path / "b.png", size=(320, 240))
    subprocess.run([cli, "render", str(tiny), "-o", str(tmp_path / "c.png"), "--size", "320x240"],
                   check=True, capture_output=True)
    a, b, c = ((tmp_path / n).read_bytes() for n in ("a.png", "b.png", "c.png"))
    assert a == c                                    # the same pixels as the CLI's
    assert b == a                                    # from memory as from the file


def test_render_a_simulation_to_mp4_and_frames(tmp_path):
    s = wc.simulate("forward", seconds=1)
    st = wc.render(s, tmp_path / "m.mp4", size=(160, 120))
    assert st["frames"] == 31                       # t = 0, 1/30, ..., 1 s
    with open(tmp_path / "m.mp4", "rb") as f:
        assert f.read(12)[4:8] == b"ftyp"
    wc.render(s, tmp_path / "frames", size=(160, 120), end=0.5)
    pngs = sorted(os.listdir(tmp_path / "frames"))
    assert 14 <= len(pngs) <= 16 and all(p.startswith("frame_") for p in pngs)
    with pytest.raises(wc.Error) as e:
        wc.render(s, tmp_path / "missing" / "dir" / "x.png")
    assert "x.png" in str(e.value)
    with pytest.raises(ValueError, match="camera"):
        wc.render(s, tmp_path / "y.png", camera="drone")
    assert not os.path.exists(tmp_path / "y.png")


def test_render_with_a_prediction_like_the_cli(tmp_path):
    """paths=Prediction draws what `render --path` draws from `predict -o`'s CSV."""
    cli = _cli()
    tiny = FIXTURES / "render" / "tiny.wcon"
    subprocess.run([cli, "predict", str(tiny), "--ratio", "7", "-o", str(tmp_path / "p.csv")],
                   check=True, capture_output=True)
    subprocess.run([cli, "render", str(tiny), "-o", str(tmp_path / "cli.png"), "--size", "320x240",
                    "--path", str(tmp_path / "p.csv")], check=True, capture_output=True)
    wc.render(tiny, tmp_path / "py.png", size=(320, 240), paths=wc.predict(tiny, ratio=7))
    wc.render(tiny, tmp_path / "plain.png", size=(320, 240))
    py, c, plain = ((tmp_path / n).read_bytes() for n in ("py.png", "cli.png", "plain.png"))
    assert py == c and py != plain
