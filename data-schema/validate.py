"""Checks tangle state files against data-schema/schema.json with h5py.

Usage: python data-schema/validate.py FILE_OR_DIR...   (exit 0 when every file matches)
"""
import json
import pathlib
import sys

import h5py
import numpy as np

SCHEMA = json.loads((pathlib.Path(__file__).parent / "schema.json").read_text())

DTYPES = {
    "float64": np.float64, "uint32": np.uint32, "uint64": np.uint64, "uint8": np.uint8,
}


def dtype_ok(value, want):
    if want == "str":
        return isinstance(value, (str, bytes)) or (hasattr(value, "dtype") and h5py.check_string_dtype(value.dtype) is not None)
    return np.dtype(getattr(value, "dtype", type(value))) == np.dtype(DTYPES[want])


def check(path):
    errors = []
    with h5py.File(path, "r") as f:
        for name, want in SCHEMA["root_attributes"].items():
            if name not in f.attrs:
                errors.append(f"missing root attribute {name}")
            elif want == "str" and not isinstance(f.attrs[name], str):
                errors.append(f"root attribute {name} is {type(f.attrs[name]).__name__}, not str")
            elif want != "str" and np.asarray(f.attrs[name]).dtype != np.dtype(DTYPES[want]):
                errors.append(f"root attribute {name} has dtype {np.asarray(f.attrs[name]).dtype}, not {want}")
        if f.attrs.get("schema_version") != SCHEMA["schema_version"]:
            errors.append(f"schema_version {f.attrs.get('schema_version')} != {SCHEMA['schema_version']}")
        sizes = {}
        n = f["particles/position"].shape[0]
        sizes = {"n": n, "n+1": n + 1, "4n": 4 * n, "s": f["staples/shape"].shape[0],
                 "s+1": f["staples/shape"].shape[0] + 1, "b": f["bonds/i"].shape[0],
                 "p": f["contacts/partner"].shape[0], "w": f["boundaries/force"].shape[0]}
        expected = dict(SCHEMA["datasets"])
        for group, spec in SCHEMA["optional_groups"].items():
            if group in f:
                expected.update(spec["datasets"])
                # Written whenever known (e.g. not before a converted world's first step).
                expected.update({k: v for k, v in spec.get("optional_datasets", {}).items() if k in f})
        for name, spec in expected.items():
            if name not in f:
                errors.append(f"missing dataset {name}")
                continue
            ds = f[name]
            want_shape = tuple(sizes[d] if isinstance(d, str) else d for d in spec["shape"])
            if ds.shape != want_shape:
                errors.append(f"{name}: shape {ds.shape}, expected {want_shape} ({spec['shape']})")
            if spec["dtype"] == "str":
                if h5py.check_string_dtype(ds.dtype) is None:
                    errors.append(f"{name}: not a string dataset")
            elif ds.dtype != np.dtype(DTYPES[spec["dtype"]]):
                errors.append(f"{name}: dtype {ds.dtype}, expected {spec['dtype']}")
            if "units" in spec and ds.attrs.get("units") != spec["units"]:
                errors.append(f"{name}: units {ds.attrs.get('units')!r}, expected {spec['units']!r}")
        for group, attrs in SCHEMA["group_attributes"].items():
            for a in attrs:
                if a not in f[group].attrs or not isinstance(f[group].attrs[a], str):
                    errors.append(f"{group}: missing string attribute {a}")
        stage = f.attrs.get("stage")
        for group in SCHEMA["series_by_stage"].get(stage, []):
            if group not in f:
                errors.append(f"stage {stage}: missing series group {group}")
                continue
            # The entanglement record is all or nothing: vibration states stored before it
            # existed lack it (their job hash did not change), later ones carry every column.
            tracked = any(n.startswith("entanglement_") for n in f[group])
            for col, units in SCHEMA["series"][group].items():
                key = f"{group}/{col}"
                if col.startswith("entanglement_") and not tracked:
                    continue
                if key not in f:
                    errors.append(f"missing series {key}")
                elif f[key].ndim != 1 or f[key].dtype != np.float64 or f[key].attrs.get("units") != units:
                    errors.append(f"{key}: expected 1-D float64 with units {units!r}")
        if not np.allclose(np.linalg.norm(f["particles/orientation"][...], axis=1), 1.0, atol=1e-9):
            errors.append("particles/orientation: not unit quaternions")
    return errors


def main(args):
    files = []
    for a in args:
        p = pathlib.Path(a)
        # State files only: the analysis tables (analysis/analysis.h5) and the viewer files
        # (*.view.h5, checked through VTK by tests/view/check_views.py) have their own layouts.
        files += sorted(
            q for q in p.rglob("*.h5")
            if q.name != "analysis.h5" and not q.name.endswith(".view.h5") and not q.name.startswith("failure_")
        ) if p.is_dir() else [p]
    if not files:
        print("no .h5 files found", file=sys.stderr)
        return 1
    bad = 0
    for p in files:
        errs = check(p)
        if errs:
            bad += 1
            print(f"{p}: {len(errs)} problem(s)")
            for e in errs:
                print(f"  - {e}")
    print(f"{len(files) - bad} passed, {bad} failed")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
