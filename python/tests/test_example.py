"""python/examples/fit_recordings.py writes the table `wormcrawl fit DIR` writes, byte for byte."""
import csv
import os
import subprocess
import sys

import numpy as np
import pytest

from conftest import SOURCE, track_worm, wave_worm, write_csv


def test_fit_a_directory_like_the_cli(tmp_path):
    cli = os.environ.get("WC_CLI")
    if not cli:
        pytest.skip("SKIP: WC_CLI (the wormcrawl binary) not set")
    d = tmp_path / "recordings"
    (d / "day2").mkdir(parents=True)
    for i, s in enumerate((0.3, 0.6)):
        write_csv(d / f"wave_{i}.csv", *wave_worm(slip=s))
    write_csv(d / "day2" / "track.csv", *track_worm())
    x, y, t = wave_worm(slip=0.5, nframes=4)
    x[:] = np.nan                                 # no skeleton at all: an error row
    write_csv(d / "day2" / "empty.csv", x, y, t)
    (d / "broken.wcon").write_text("{ not json")  # unreadable: an error row
    (d / "notes.txt").write_text("not a recording")  # ignored
    (d / ".hidden.csv").write_text("ignored")
    ours, theirs = tmp_path / "py.csv", tmp_path / "cli.csv"
    env = dict(os.environ)
    r = subprocess.run([sys.executable, str(SOURCE / "python" / "examples" / "fit_recordings.py"),
                        str(d), "-o", str(ours), "-j", "2"], env=env, capture_output=True, text=True)
    assert r.returncode == 1, r.stderr             # 1: some recording failed, table complete
    subprocess.run([cli, "fit", str(d), "-o", str(theirs), "-j", "2"], capture_output=True)
    a, b = ours.read_text(), theirs.read_text()
    assert a == b
    rows = a.splitlines()
    assert len(rows) == 1 + 5 and rows[0].startswith("file,worm,strain,frames,K,")
    assert sum(1 for l in rows[1:] if not next(csv.reader([l]))[9]) == 3   # three fitted, two error rows
