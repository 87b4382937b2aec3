"""Headless snapshots of a tangle run through VTK (pip `vtk` 9.x, EGL offscreen, no display).

    python tools/render.py RUN_DIR OUT_DIR          # every chain's key states
    python tools/render.py --state X.xdmf --mode staple|force_chain OUT.png

Reads each state's XDMF sidecar through vtkXdmfReader (the same path ParaView takes). Per
chain: the bed after pluviation, after the last vibration state, during each pull at its
snapshots, and the force-chain view at each pull's end (staples in the 75 % set coloured by the
backbone force they carry, the rest light grey). Spheres are glyphs below 50,000 and
point-Gaussian impostors above. `tangle analyze` runs this with TANGLE_PYTHON.
"""

import argparse
import colorsys
import glob
import os
import re
import sys

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import vtk  # noqa: E402
from vtk.util import numpy_support  # noqa: E402

GLYPH_LIMIT = 50_000
SIZE = (1280, 860)
GREY = (0.82, 0.82, 0.82)


def read_blocks(path):
    """The particles, walls and rods datasets of one state sidecar."""
    r = vtk.vtkXdmfReader()
    r.SetFileName(path)
    r.Update()
    out = r.GetOutputDataObject(0)
    blocks = {}

    def walk(obj):
        if obj is None:
            return
        if obj.IsA("vtkMultiBlockDataSet"):
            for i in range(obj.GetNumberOfBlocks()):
                meta = obj.GetMetaData(i)
                child = obj.GetBlock(i)
                name = meta.Get(vtk.vtkCompositeDataSet.NAME()) if meta else None
                if child is not None and not child.IsA("vtkMultiBlockDataSet"):
                    blocks[name] = child
                else:
                    walk(child)

    walk(out)
    return blocks


def staple_colours(n):
    """A categorical lookup table: neighbouring staple indices get distant hues."""
    lut = vtk.vtkLookupTable()
    lut.SetNumberOfTableValues(max(n, 1))
    golden = 0.618033988749895
    for k in range(max(n, 1)):
        h = (k * golden) % 1.0
        s = 0.55 + 0.35 * ((k * 7) % 3) / 2
        v = 0.95 - 0.25 * ((k * 5) % 2)
        c = colorsys.hsv_to_rgb(h, s, v)
        lut.SetTableValue(k, c[0], c[1], c[2], 1.0)
    lut.SetTableRange(0, max(n - 1, 1))
    lut.Build()
    return lut


# Ends of the force colour map (a plasma-like ramp with no grey in it, so members never look
# like the light-grey non-members).
FORCE_LOW = (0.13, 0.03, 0.55)
FORCE_MID = (0.80, 0.28, 0.47)
FORCE_HIGH = (0.98, 0.80, 0.10)


def force_lut(lo, hi):
    """Dark blue-violet (lowest force in the chain) to yellow (highest); NaN light grey."""
    lut = vtk.vtkLookupTable()
    lut.SetNumberOfTableValues(256)
    ctf = vtk.vtkColorTransferFunction()
    ctf.AddRGBPoint(0.0, *FORCE_LOW)
    ctf.AddRGBPoint(0.5, *FORCE_MID)
    ctf.AddRGBPoint(1.0, *FORCE_HIGH)
    for i in range(256):
        c = ctf.GetColor(i / 255)
        lut.SetTableValue(i, c[0], c[1], c[2], 1.0)
    lut.SetTableRange(lo, hi if hi > lo else lo + 1e-12)
    lut.SetNanColor(GREY[0], GREY[1], GREY[2], 1.0)
    lut.Build()
    return lut


def particle_actor(pts, colour_array, lut):
    n = pts.GetNumberOfPoints()
    pts.GetPointData().SetActiveScalars(colour_array)
    if n <= GLYPH_LIMIT:
        sphere = vtk.vtkSphereSource()
        sphere.SetRadius(1.0)
        res = 14 if n < 5000 else 8
        sphere.SetThetaResolution(res)
        sphere.SetPhiResolution(res)
        mapper = vtk.vtkGlyph3DMapper()
        mapper.SetInputData(pts)
        mapper.SetSourceConnection(sphere.GetOutputPort())
        mapper.SetScaleArray("radius")
        mapper.SetScaleModeToScaleByMagnitude()
    else:
        mapper = vtk.vtkPointGaussianMapper()
        mapper.SetInputData(pts)
        mapper.SetScaleArray("radius")
        mapper.EmissiveOff()
        # Shade each splat as a sphere seen head-on: discard outside the unit disc, darken
        # towards the rim (a cheap impostor, ~0.3 s for 50,000 spheres).
        mapper.SetSplatShaderCode(
            "//VTK::Color::Impl\n"
            "float rr = dot(offsetVCVSOutput.xy, offsetVCVSOutput.xy);\n"
            "if (rr > 1.0) { discard; }\n"
            "float shade = sqrt(1.0 - rr);\n"
            "ambientColor *= shade;\n"
            "diffuseColor *= shade;\n"
        )
    mapper.SetScalarModeToUsePointFieldData()
    mapper.SelectColorArray(colour_array)
    mapper.SetLookupTable(lut)
    mapper.UseLookupTableScalarRangeOn()
    mapper.ScalarVisibilityOn()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    p = actor.GetProperty()
    p.SetAmbient(0.25)
    p.SetDiffuse(0.8)
    p.SetSpecular(0.1)
    return actor


def boundary_actors(blocks):
    actors = []
    walls = blocks.get("walls")
    if walls is not None and walls.GetNumberOfCells() > 0:
        m = vtk.vtkDataSetMapper()
        m.SetInputData(walls)
        m.ScalarVisibilityOff()
        a = vtk.vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(0.55, 0.65, 0.75)
        a.GetProperty().SetOpacity(0.18)
        actors.append(a)
        e = vtk.vtkExtractEdges()
        e.SetInputData(walls)
        em = vtk.vtkPolyDataMapper()
        em.SetInputConnection(e.GetOutputPort())
        em.ScalarVisibilityOff()
        ea = vtk.vtkActor()
        ea.SetMapper(em)
        ea.GetProperty().SetColor(0.35, 0.42, 0.5)
        actors.append(ea)
    rods = blocks.get("rods")
    if rods is not None and rods.GetNumberOfCells() > 0:
        geo = vtk.vtkGeometryFilter()
        geo.SetInputData(rods)
        rods.GetPointData().SetActiveScalars("radius")
        tube = vtk.vtkTubeFilter()
        tube.SetInputConnection(geo.GetOutputPort())
        tube.SetVaryRadiusToVaryRadiusByAbsoluteScalar()
        tube.SetNumberOfSides(24)
        tube.CappingOn()
        m = vtk.vtkPolyDataMapper()
        m.SetInputConnection(tube.GetOutputPort())
        m.ScalarVisibilityOff()
        a = vtk.vtkActor()
        a.SetMapper(m)
        a.GetProperty().SetColor(0.25, 0.25, 0.28)
        a.GetProperty().SetSpecular(0.4)
        actors.append(a)
    return actors


def colour_bar(lut, title, labels=5):
    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle(title)
    bar.SetNumberOfLabels(labels)
    bar.SetLabelFormat("%.2e")
    bar.SetOrientationToVertical()
    bar.GetPositionCoordinate().SetCoordinateSystemToNormalizedViewport()
    bar.GetPositionCoordinate().SetValue(0.87, 0.12)
    bar.SetWidth(0.11)
    bar.SetHeight(0.76)
    for t in (bar.GetTitleTextProperty(), bar.GetLabelTextProperty()):
        t.SetColor(0.1, 0.1, 0.1)
        t.ShadowOff()
        t.ItalicOff()
        t.BoldOff()
    bar.GetTitleTextProperty().SetFontSize(16)
    bar.GetLabelTextProperty().SetFontSize(13)
    bar.UnconstrainedFontSizeOn()
    return bar


def render_state(path, mode, out_png, title=""):
    """Renders one state sidecar in `mode` ('staple' or 'force_chain') to `out_png`."""
    blocks = read_blocks(path)
    pts = blocks.get("particles")
    if pts is None:
        raise SystemExit(f"{path}: no particles grid")
    pd = pts.GetPointData()
    ren = vtk.vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    if mode == "staple":
        staple = numpy_support.vtk_to_numpy(pd.GetArray("staple"))
        n = int(staple.max()) + 1 if staple.size else 1
        lut = staple_colours(n)
        ren.AddActor(particle_actor(pts, "staple", lut))
        bar = None
    else:
        force = numpy_support.vtk_to_numpy(pd.GetArray("backbone_force")).astype(float)
        member = numpy_support.vtk_to_numpy(pd.GetArray("in_force_chain")) > 0
        shown = force.copy()
        shown[~member] = float("nan")
        arr = numpy_support.numpy_to_vtk(shown, deep=1)
        arr.SetName("chain_force")
        pd.AddArray(arr)
        if member.any():
            lo, hi = float(force[member].min()), float(force[member].max())
        else:
            lo, hi = 0.0, 1.0
        lut = force_lut(lo, hi)
        ren.AddActor(particle_actor(pts, "chain_force", lut))
        bar = colour_bar(lut, "backbone force (N)\n75 % force chain;\nothers grey")
        ren.AddViewProp(bar)
    for a in boundary_actors(blocks):
        ren.AddActor(a)
    if title:
        t = vtk.vtkTextActor()
        t.SetInput(title)
        t.GetTextProperty().SetFontSize(20)
        t.GetTextProperty().SetColor(0.1, 0.1, 0.1)
        t.SetDisplayPosition(16, SIZE[1] - 36)
        ren.AddViewProp(t)
    # An oblique view from the front-left, above: the length (x) across the picture so both rod
    # sets and the neck between them are visible.
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(0, 0, 0)
    cam.SetPosition(0.25, -1.0, 0.7)
    cam.SetViewUp(0, 0, 1)
    ren.ResetCamera()  # every actor: the bed, the walls to the bed's height, the rods
    cam.Zoom(1.2 if mode == "staple" else 1.05)
    ren.ResetCameraClippingRange()
    lk = vtk.vtkLightKit()
    lk.AddLightsToRenderer(ren)
    rw = vtk.vtkRenderWindow()
    rw.SetOffScreenRendering(1)
    rw.SetSize(*SIZE)
    rw.AddRenderer(ren)
    rw.Render()
    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(rw)
    w2i.ReadFrontBufferOff()
    w2i.Update()
    png = vtk.vtkPNGWriter()
    png.SetFileName(out_png)
    png.SetInputConnection(w2i.GetOutputPort())
    png.Write()
    return lut


def chain_label(chain):
    m = re.match(r"theta(\d+\.?\d*)_seed(\d+)", os.path.basename(chain))
    # VTK's built-in font has no θ or degree sign.
    return f"theta = {float(m.group(1)):g} deg, seed {m.group(2)}" if m else os.path.basename(chain)


def render_run(run_dir, out_dir):
    os.makedirs(out_dir, exist_ok=True)
    written = []
    for chain in sorted(glob.glob(os.path.join(run_dir, "theta*_seed*"))):
        label = chain_label(chain)
        name = os.path.basename(chain)
        jobs = []
        p = os.path.join(chain, "pluviation.xdmf")
        if os.path.exists(p):
            jobs.append((p, "staple", f"{label}: after pluviation"))
        vib = sorted(glob.glob(os.path.join(chain, "vibration_N*.xdmf")))
        if vib:
            n = int(re.search(r"_N(\d+)", vib[-1]).group(1))
            jobs.append((vib[-1], "staple", f"{label}: after {n} vibration cycles"))
        for end in sorted(glob.glob(os.path.join(chain, "pull_N??????.xdmf"))):
            n = int(re.search(r"_N(\d+)", end).group(1))
            for snap in sorted(glob.glob(end[: -len(".xdmf")] + "_u*.xdmf")):
                u = float(re.search(r"_u(\d+\.\d+)", snap).group(1))
                jobs.append((snap, "staple", f"{label}: pull from N = {n}, u/L = {u:g}"))
                if u > 0:
                    # The paper's Fig. 9 shows the chains during the pull, where the neck forms.
                    jobs.append((snap, "force_chain", f"{label}: force chain, pull from N = {n}, u/L = {u:g}"))
            jobs.append((end, "force_chain", f"{label}: force chain at the end of the pull from N = {n}"))
        for path, mode, title in jobs:
            stem = os.path.basename(path)[: -len(".xdmf")]
            suffix = "_force_chain" if mode == "force_chain" else ""
            out = os.path.join(out_dir, f"{name}_{stem}{suffix}.png")
            render_state(path, mode, out, title)
            written.append(out)
    return written


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("args", nargs="+", help="RUN_DIR OUT_DIR, or with --state: OUT.png")
    ap.add_argument("--state", help="render this one sidecar")
    ap.add_argument("--mode", default="staple", choices=["staple", "force_chain"])
    ap.add_argument("--title", default="")
    a = ap.parse_args()
    if a.state:
        render_state(a.state, a.mode, a.args[0], a.title)
        print(a.args[0])
        return
    if len(a.args) != 2:
        ap.error("expected RUN_DIR OUT_DIR")
    for f in render_run(a.args[0], a.args[1]):
        print(f)


if __name__ == "__main__":
    sys.exit(main())
