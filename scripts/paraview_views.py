"""Open a seepsph run in ParaView with the views an engineer reads (docs/paraview.md).

    pvpython scripts/paraview_views.py RUN_DIR [--time T] [--screenshot views.png]
    paraview --script=scripts/paraview_views.py      (then set RUN_DIR below or in the env)

RUN_DIR is a run folder written with `--vtk` (its particles.pvd; else last_good.pvd). Six
views of one time, the particles drawn as discs of diameter dx: the phases (`kind`), the pore
pressure, the hydraulic head, the upward hydraulic gradient (0 to the soil's critical
gradient), the mean effective stress and the shear strain. --time picks the time (default:
the last); --screenshot saves the layout as a PNG (offscreen with pvpython --force-offscreen-rendering).
"""
import argparse
import os
import re
import sys
import xml.etree.ElementTree as ET

from paraview.simple import (
    ColorBy,
    CreateLayout,
    CreateView,
    GetColorTransferFunction,
    GetScalarBar,
    PVDReader,
    Render,
    SaveScreenshot,
    Show,
)

# (array, component or None, title, fixed range or None)
VIEWS = [
    ("kind", None, "phase", None),
    ("pore_pressure", None, "pore pressure [Pa]", None),
    ("hydraulic_head", None, "hydraulic head [m]", None),
    ("hydraulic_gradient", "Y", "upward hydraulic gradient i_y [-]", "critical"),
    ("mean_effective_stress", None, "mean effective stress p' [Pa]", None),
    ("shear_strain", None, "shear strain [-]", (0, 0.2)),
]


# The kinds a VTU holds (idle slots are not written) and the frames' phase colours.
KINDS = [(0, "water"), (1, "soil"), (2, "wall"), (3, "pile"), (4, "held soil"), (6, "sediment")]
KIND_COLOURS = [
    (0.149, 0.408, 0.839),
    (0.894, 0.722, 0.416),
    (0.502, 0.502, 0.502),
    (0.176, 0.176, 0.204),
    (0.627, 0.502, 0.306),
    (0.769, 0.282, 0.118),
]


def field_value(vtu, name):
    """A FieldData scalar of a seepsph VTU (dx, porosity, ...), or None."""
    with open(vtu, "rb") as f:
        head = f.read(8192).decode("ascii", "replace")
    m = re.search(r'Name="%s"[^>]*>([^<]+)<' % re.escape(name), head)
    return float(m.group(1)) if m else None


def datasets(run):
    """The collection of a run folder and its (time, file) entries."""
    for name in ("particles.pvd", "last_good.pvd"):
        pvd = os.path.join(run, name)
        if os.path.exists(pvd):
            entries = [
                (float(e.get("timestep")), os.path.join(run, e.get("file")))
                for e in ET.parse(pvd).getroot().iter("DataSet")
            ]
            if entries:
                return pvd, entries
    sys.exit("error: %s has no particles.pvd or last_good.pvd (run with --vtk)" % run)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", nargs="?", default=os.environ.get("RUN_DIR", "."))
    ap.add_argument("--time", type=float, default=None)
    ap.add_argument("--screenshot", default=None)
    ap.add_argument("--critical-gradient", type=float, default=None,
                    help="top of the gradient's colour range (default: from the run's summary.json)")
    a = ap.parse_args()
    pvd, entries = datasets(a.run)
    t = entries[-1][0] if a.time is None else a.time
    vtu = min(entries, key=lambda e: abs(e[0] - t))[1]
    dx = field_value(vtu, "dx") or 0.01
    i_c = a.critical_gradient
    if i_c is None:
        try:
            import json
            with open(os.path.join(a.run, "summary.json")) as f:
                i_c = json.load(f)["derived"]["critical_gradient"]
        except (OSError, KeyError, ValueError):
            i_c = 1.0
    reader = PVDReader(FileName=pvd)
    layout = CreateLayout("seepsph")
    # A 3 x 2 grid: split the layout's cell 0 into rows 1 and 2, each row into thirds.
    layout.SplitVertical(0, 0.5)
    cells = []
    for row in (1, 2):
        layout.SplitHorizontal(row, 1.0 / 3.0)
        right = 2 * row + 2
        layout.SplitHorizontal(right, 0.5)
        cells += [2 * row + 1, 2 * right + 1, 2 * right + 2]
    for k, (array, comp, title, rng) in enumerate(VIEWS):
        view = CreateView("RenderView")
        view.ViewTime = t
        view.InteractionMode = "2D"
        view.CameraParallelProjection = 1
        view.OrientationAxesVisibility = 0
        layout.AssignView(cells[k], view)
        disp = Show(reader, view)
        disp.SetRepresentationType("Point Gaussian")
        disp.GaussianRadius = 0.5 * dx
        disp.ShaderPreset = "Plain circle"
        if comp:
            ColorBy(disp, ("POINTS", array, comp))
        else:
            ColorBy(disp, ("POINTS", array))
        lut = GetColorTransferFunction(array)
        if array == "kind":
            # The phases as categories, with their names in the legend.
            lut.InterpretValuesAsCategories = 1
            lut.Annotations = sum(([str(k), n] for k, n in KINDS), [])
            lut.IndexedColors = [x for c in KIND_COLOURS for x in c]
        if rng == "critical":
            rng = (0.0, i_c)
        if array == "kind":
            pass
        elif rng:
            lut.RescaleTransferFunction(rng[0], rng[1])
            lut.AutomaticRescaleRangeMode = "Never"
        else:
            disp.RescaleTransferFunctionToDataRange(False, True)
        lut.NanOpacity = 0.0
        bar = GetScalarBar(lut, view)
        bar.Title = title
        bar.ComponentTitle = ""
        bar.Orientation = "Horizontal"
        bar.WindowLocation = "Lower Center"
        disp.SetScalarBarVisibility(view, True)
        view.ResetCamera()
        Render(view)
    print("%s at t = %g s, dx = %g m, %d views" % (pvd, t, dx, len(VIEWS)))
    if a.screenshot:
        SaveScreenshot(a.screenshot, layout, ImageResolution=[1800, 900])
        print("wrote", a.screenshot)


if __name__ == "__main__":
    main()
