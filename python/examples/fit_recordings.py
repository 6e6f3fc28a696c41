#!/usr/bin/env python3
"""Fit the drag ratio K of every recording in a directory into one CSV table (no pandas).

    /usr/bin/python3 python/examples/fit_recordings.py DIR... -o table.csv [-j N] [--frames N]

Each DIR is searched recursively (names in byte order; hidden entries skipped) for .wcon .zip
.mat .hdf5 .h5 .csv .npy .json files; a plain file is used as it is. One row per recording and
worm, in input order whatever -j: file,worm,strain,frames,K,diverged,fit_error,
obs_distance_um,pred_distance_um,error,K_lo,K_hi (K's 95 % interval, "inf": no upper bound) -- the table `wormcrawl fit DIR -o table.csv` writes,
byte for byte (tested: python/tests/test_example.py). A file that cannot be read or fitted gets
a row whose error column says why; the others still complete. Files run in parallel threads
(-j, default 2): the library releases the GIL while it reads and fits.
"""
import argparse
import csv
import os
import sys
from concurrent.futures import ThreadPoolExecutor

import wormcrawl

EXTENSIONS = (".wcon", ".zip", ".mat", ".hdf5", ".h5", ".csv", ".npy", ".json")
COLUMNS = ["file", "worm", "strain", "frames", "K", "diverged", "fit_error", "obs_distance_um",
           "pred_distance_um", "error", "K_lo", "K_hi"]


def recordings(inputs):
    """The files to fit, in order: directories searched recursively by byte order of names."""
    out = []

    def walk(d):
        for name in sorted(os.listdir(d), key=os.fsencode):
            if name.startswith("."):
                continue
            p = d + ("" if d.endswith("/") else "/") + name
            if os.path.isdir(p):
                walk(p)
            elif os.path.isfile(p) and name.lower().endswith(EXTENSIONS):
                out.append(p)

    for i in inputs:
        walk(i) if os.path.isdir(i) else out.append(i)
    return out


def num(v):
    return f"{v:.10g}" if v == v and abs(v) != float("inf") else ""


def bound(v):
    """An interval bound as the CLI writes it: "inf" for no bound, empty for none."""
    return "inf" if v == float("inf") else num(v)


def fit_file(path, frames):
    """The table rows of one file (every worm); problems become error rows."""
    try:
        rec = wormcrawl.read(path, frames=frames)
    except wormcrawl.Error as e:
        return [[path, "", "", "", "", "", "", "", "", str(e), "", ""]]
    if not rec.worms:
        return [[path, "", "", "", "", "", "", "", "", f"{path}: no worms in the file", "", ""]]
    rows = []
    for w in rec.worms:
        try:
            f = wormcrawl.fit(w)
        except wormcrawl.Error as e:
            rows.append([path, w.id, rec.strain, "", "", "", "", "", "", str(e), "", ""])
            continue
        obs = float("nan") if w.posture_only else f["obs_distance_um"]
        rows.append([path, w.id, rec.strain, str(f["frames"]), num(f["K"]), str(int(f["diverged"])),
                     num(f["fit_error"]), num(obs), num(f["pred_distance_um"]), "",
                     bound(f["K_lo"]), bound(f["K_hi"])])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs", nargs="+", metavar="DIR", help="directories or files")
    ap.add_argument("-o", "--output", required=True, help="the CSV table to write")
    ap.add_argument("-j", "--jobs", type=int, default=2, help="files fitted at once (threads)")
    ap.add_argument("--frames", type=int, default=0, help="use only the first N frames")
    a = ap.parse_args(argv)
    files = recordings(a.inputs)
    if not files:
        ap.error("no recordings found")
    with ThreadPoolExecutor(max(1, a.jobs)) as ex:
        results = list(ex.map(lambda p: fit_file(p, a.frames), files))
    tmp = a.output + ".tmp"
    with open(tmp, "w", newline="") as f:               # written whole, then renamed
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        for rows in results:
            w.writerows(rows)
    os.replace(tmp, a.output)
    failed = sum(1 for rows in results for r in rows if r[9])
    print(f"{sum(map(len, results))} rows ({failed} failed) -> {a.output}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
