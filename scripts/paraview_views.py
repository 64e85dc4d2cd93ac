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
    AssignViewToLayout,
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
    ("kind", None, "phase: 0 water, 1 soil, 2 wall, 3 pile, 4 held soil, 6 sediment", (0, 6)),
    ("pore_pressure", None, "pore pressure [Pa]", None),
    ("hydraulic_head", None, "hydraulic head [m]", None),
    ("hydraulic_gradient", "Y", "upward hydraulic gradient i_y [-]", "critical"),
    ("mean_effective_stress", None, "mean effective stress p' [Pa]", None),
    ("shear_strain", None, "shear strain [-]", (0, 0.2)),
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
    for k, (array, comp, title, rng) in enumerate(VIEWS):
        view = CreateView("RenderView")
        view.ViewTime = t
        view.InteractionMode = "2D"
        view.OrientationAxesVisibility = 0
        AssignViewToLayout(view=view, layout=layout, hint=0)
        disp = Show(reader, view)
        disp.SetRepresentationType("Point Gaussian")
        disp.GaussianRadius = 0.5 * dx
        disp.ShaderPreset = "Plain circle"
        if comp:
            ColorBy(disp, ("POINTS", array, comp))
        else:
            ColorBy(disp, ("POINTS", array))
        lut = GetColorTransferFunction(array)
        if rng == "critical":
            rng = (0.0, i_c)
        if rng:
            lut.RescaleTransferFunction(rng[0], rng[1])
            lut.AutomaticRescaleRangeMode = "Never"
        else:
            disp.RescaleTransferFunctionToDataRange(False, True)
        lut.NanOpacity = 0.0
        bar = GetScalarBar(lut, view)
        bar.Title = title
        bar.ComponentTitle = ""
        disp.SetScalarBarVisibility(view, True)
        view.ResetCamera()
        Render(view)
    print("%s at t = %g s, dx = %g m, %d views" % (pvd, t, dx, len(VIEWS)))
    if a.screenshot:
        SaveScreenshot(a.screenshot, layout, ImageResolution=[1800, 900])
        print("wrote", a.screenshot)


if __name__ == "__main__":
    main()
