"""Load a WCON file with the WCON reference package (openworm/tracker-commons, src/Python: not part
of this repository; fetch it beside and point WC_TRACKER_COMMONS at its src/Python), as a user of
that package would: load_from_file with schema validation. The package dates from 2016-2019 and
uses SciPy and pandas APIs since removed; the shims below restore exactly those, nothing else.

    python3 load.py TRACKER_COMMONS_SRC_PYTHON FILE.wcon   -> prints worms, frames, aspects
"""
import sys
import scipy.constants as sc
import pandas as pd
# the reference package (2016-2019) uses APIs that SciPy >= 1.0 and pandas >= 1.0 removed
for n, f in {"F2C": lambda v: (v - 32) * 5 / 9, "C2F": lambda v: v * 9 / 5 + 32,
             "K2C": lambda v: v - 273.15, "C2K": lambda v: v + 273.15}.items():
    if not hasattr(sc, n):
        setattr(sc, n, f)
_set = pd.Index._set_names
def _set_names(self, values, *, level=None):
    return _set(self, [values] if isinstance(values, str) else values, level=level)
pd.Index.names = property(fget=pd.Index._get_names, fset=_set_names)
if not hasattr(pd.DataFrame, "convert_objects"):
    pd.DataFrame.convert_objects = lambda self, convert_numeric=True: self.apply(pd.to_numeric, errors="coerce")
_drop = pd.DataFrame.drop
def _drop_ignore(self, *a, **k):  # pandas < 0.20 ignored labels missing from a level
    if "level" in k:
        k.setdefault("errors", "ignore")
    return _drop(self, *a, **k)
pd.DataFrame.drop = _drop_ignore
sys.path.insert(0, sys.argv[1])
import json
import os
import wcon
# a checkout (not an installed package) has the schema at the repository's root, not in wcon/
_root_schema = os.path.join(sys.argv[1], "..", "..", "wcon_schema.json")
if not os.path.exists(os.path.join(os.path.dirname(wcon.__file__), "wcon_schema.json")):
    with open(_root_schema) as _f:
        wcon.WCONWorms._schema = json.load(_f)
w = wcon.WCONWorms.load_from_file(sys.argv[2], validate_against_schema=True)
print("worms", w.num_worms)
print("frames", w.data.shape[0])
print("aspects", " ".join(sorted(set(k[1] for k in w.data.columns))))
print("points", max(k[2] for k in w.data.columns if k[1] == "x") + 1)
