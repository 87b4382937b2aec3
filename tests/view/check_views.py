"""Checks a run folder's viewer files through VTK, as ParaView reads them.

    python tests/view/check_views.py RUN_DIR

Every state sidecar (`<state>.xdmf`) is read with vtkXdmfReader and each array is compared,
exactly, with the h5py read of the HDF5 path it names; each temporal collection must list its
states as time steps. Then one force-chain snapshot is rendered and checked: not blank, not
saturated, and both ends of the force colour map appear in the scene (outside the colour bar).
Exit code 0 only if everything holds.
"""

import glob
import os
import sys
import xml.etree.ElementTree as ET

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import h5py  # noqa: E402
import numpy as np  # noqa: E402
import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
import render  # noqa: E402

failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL", what)


def h5(sidecar, ref):
    file, path = ref.strip().split(":", 1)
    with h5py.File(os.path.join(os.path.dirname(sidecar), file), "r") as f:
        return f[path][()]


def check_state(sidecar):
    blocks = render.read_blocks(sidecar)
    root = ET.parse(sidecar).getroot()
    n_arrays = 0
    for grid in root.iter("Grid"):
        name = grid.get("Name")
        if grid.get("GridType") != "Uniform":
            continue
        ds = blocks.get(name)
        check(ds is not None, f"{sidecar}: grid {name} not read by vtkXdmfReader")
        if ds is None:
            continue
        geo = grid.find("Geometry/DataItem")
        pts = numpy_support.vtk_to_numpy(ds.GetPoints().GetData())
        want = h5(sidecar, geo.text)
        check(np.array_equal(pts, want), f"{sidecar}: {name} geometry differs from h5py")
        topo = grid.find("Topology/DataItem")
        conn = h5(sidecar, topo.text).reshape(-1)
        check(ds.GetNumberOfCells() == int(grid.find("Topology").get("NumberOfElements")),
              f"{sidecar}: {name} cell count")
        check(np.array_equal(conn, np.arange(conn.size)), f"{sidecar}: {name} connectivity")
        for att in grid.findall("Attribute"):
            arr = ds.GetPointData().GetArray(att.get("Name"))
            check(arr is not None, f"{sidecar}: {name}/{att.get('Name')} missing in VTK")
            if arr is None:
                continue
            got = numpy_support.vtk_to_numpy(arr)
            want = h5(sidecar, att.find("DataItem").text)
            check(got.shape == want.shape and np.array_equal(got, want),
                  f"{sidecar}: {name}/{att.get('Name')} differs from h5py")
            n_arrays += 1
    return n_arrays


def check_temporal(collection):
    r = vtk.vtkXdmfReader()
    r.SetFileName(collection)
    r.UpdateInformation()
    info = r.GetOutputInformation(0)
    key = vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()
    steps = list(info.Get(key)) if info.Has(key) else []
    root = ET.parse(collection).getroot()
    want = [float(t.get("Value")) for t in root.iter("Time")]
    check(len(want) > 0 and np.allclose(steps, want), f"{collection}: time steps {steps} != {want}")
    return len(steps)


def check_render(run_dir, out_png):
    ends = sorted(glob.glob(os.path.join(run_dir, "theta*", "pull_N??????.xdmf")))
    check(len(ends) > 0, "no pull end state to render")
    if not ends:
        return
    render.render_state(ends[-1], "force_chain", out_png, "check")
    r = vtk.vtkPNGReader()
    r.SetFileName(out_png)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    rgb = numpy_support.vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3] / 255.0
    check(rgb.std() > 0.05, f"{out_png}: blank (std {rgb.std():.3f})")
    saturated = np.mean(np.all(rgb > 0.995, axis=2) | np.all(rgb < 0.005, axis=2))
    check(saturated < 0.95, f"{out_png}: {saturated:.0%} of pixels saturated")
    scene = rgb[:, : int(0.85 * w)]  # the colour bar sits right of 0.87
    for name, c in (("low", render.FORCE_LOW), ("high", render.FORCE_HIGH)):
        d = np.linalg.norm(scene - np.array(c), axis=2)
        near = int(np.sum(d < 0.12))
        print(f"colour-map {name} end {c}: {near} scene pixels within 0.12")
        check(near >= 20, f"{out_png}: the {name} end of the colour map does not appear in the scene")


def main():
    run_dir = sys.argv[1]
    sidecars = sorted(glob.glob(os.path.join(run_dir, "theta*", "*.xdmf")))
    temporal = [s for s in sidecars if s.endswith("history.xdmf")]
    states = [s for s in sidecars if s not in temporal]
    check(len(states) > 0, "no state sidecars")
    for s in states:
        check(os.path.exists(s[: -len(".xdmf")] + ".h5"), f"{s}: no state beside it")
    arrays = sum(check_state(s) for s in states)
    steps = sum(check_temporal(t) for t in temporal)
    check(len(temporal) > 0, "no temporal collections")
    check_render(run_dir, os.path.join(run_dir, "check_force_chain.png"))
    print(f"{len(states)} sidecars, {arrays} arrays equal to h5py; {len(temporal)} temporal collections, {steps} time steps")
    print(f"{len(failures)} failures")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
