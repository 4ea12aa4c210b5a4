#!/usr/bin/python3
"""Renders a flagella run as side views of the rods (tubes, one colour per rod) and the fluid
markers (small red spheres) at a few output times, side by side in one PNG.

    /usr/bin/python3 postprocess/render_snapshots.py OUTPUT_DIR [--times T1,T2,...] [-o FILE.png]
        [--title TITLE]

Reads OUTPUT_DIR/rods.pvd and, if the run wrote it, OUTPUT_DIR/markers.pvd. --times are in s;
each is replaced by the nearest output time (default: the first, the one at 1/3, at 2/3 and
the last). The camera looks along +y with an orthographic projection, x to the right and z
up, so the motors are at the bottom as in Figs. 1-4 of Lim & Peskin (2012); the axes are in
um and the same for all panels. The default output is OUTPUT_DIR/snapshots.png.

VTK renders only with an X display: without DISPLAY the script runs itself again under
`xvfb-run -a`.
"""
import argparse
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import vtk  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from vtk.util.numpy_support import vtk_to_numpy  # noqa: E402

import flagella_run  # noqa: E402

PIXELS_PER_PANEL_HEIGHT = 1400  # twice what the PNG shows: matplotlib smooths it down
MARGIN = 0.6  # um of space around the rods in every panel


def read_rods(path):
    """[(rod index, node positions from the motor to the free end)], one per poly line."""
    poly = flagella_run.read_poly(path)
    X = vtk_to_numpy(poly.GetPoints().GetData())
    rod = vtk_to_numpy(poly.GetPointData().GetArray("rod"))
    rods = []
    lines = poly.GetLines()
    lines.InitTraversal()
    ids = vtk.vtkIdList()
    while lines.GetNextCell(ids):
        nodes = [ids.GetId(k) for k in range(ids.GetNumberOfIds())]
        rods.append((int(rod[nodes[0]]), X[nodes]))
    return rods


def read_markers(path):
    """Marker positions (n x 3) of a poly data file of points, with or without vertex cells."""
    points = flagella_run.read_poly(path).GetPoints()
    return np.zeros((0, 3)) if points is None else vtk_to_numpy(points.GetData())


def nearest(entries, t):
    return min(entries, key=lambda entry: abs(entry[0] - t))


def view_box(frames):
    """(x0, x1, z0, z1) of a region holding the rods of all frames, at least 0.6 as wide as high."""
    X = np.concatenate([X for _, rods, _ in frames for _, X in rods])
    x0, x1 = X[:, 0].min() - MARGIN, X[:, 0].max() + MARGIN
    z0, z1 = X[:, 2].min() - MARGIN, X[:, 2].max() + MARGIN
    half_width = max(x1 - x0, 0.6 * (z1 - z0)) / 2
    xc = (x0 + x1) / 2
    return xc - half_width, xc + half_width, z0, z1


def sphere_glyphs(points, radius, color):
    poly = vtk.vtkPolyData()
    vtk_points = vtk.vtkPoints()
    for p in points:
        vtk_points.InsertNextPoint(*p)
    poly.SetPoints(vtk_points)
    sphere = vtk.vtkSphereSource()
    sphere.SetRadius(radius)
    sphere.SetThetaResolution(12)
    sphere.SetPhiResolution(12)
    mapper = vtk.vtkGlyph3DMapper()
    mapper.SetInputData(poly)
    mapper.SetSourceConnection(sphere.GetOutputPort())
    mapper.ScalingOff()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    actor.GetProperty().SetColor(*color)
    return actor


def tube(X, radius, color):
    line = vtk.vtkPolyData()
    points = vtk.vtkPoints()
    for p in X:
        points.InsertNextPoint(*p)
    line.SetPoints(points)
    cells = vtk.vtkCellArray()
    cells.InsertNextCell(len(X), list(range(len(X))))
    line.SetLines(cells)
    tubes = vtk.vtkTubeFilter()
    tubes.SetInputData(line)
    tubes.SetRadius(radius)
    tubes.SetNumberOfSides(20)
    tubes.CappingOn()
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputConnection(tubes.GetOutputPort())
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetColor(*color)
    prop.SetSpecular(0.3)
    prop.SetSpecularPower(20)
    return actor


def render(rods, markers, box, radius):
    """RGB image (rows from the top) of one side view covering box = (x0, x1, z0, z1)."""
    x0, x1, z0, z1 = box
    renderer = vtk.vtkRenderer()
    renderer.SetBackground(1, 1, 1)
    for r, X in rods:
        renderer.AddActor(tube(X, radius, to_rgb(f"C{r % 10}")))
    renderer.AddActor(sphere_glyphs([X[0] for _, X in rods], 2.5 * radius, (0.3, 0.3, 0.3)))
    if len(markers):
        renderer.AddActor(sphere_glyphs(markers, 0.8 * radius, (0.9, 0.0, 0.0)))
    height = PIXELS_PER_PANEL_HEIGHT
    width = round(height * (x1 - x0) / (z1 - z0))
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.AddRenderer(renderer)
    window.SetSize(width, height)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    y = np.mean(np.concatenate([X for _, X in rods])[:, 1])
    camera.SetFocalPoint((x0 + x1) / 2, y, (z0 + z1) / 2)
    camera.SetPosition((x0 + x1) / 2, y - 100, (z0 + z1) / 2)
    camera.SetViewUp(0, 0, 1)
    camera.SetParallelScale((z1 - z0) / 2)
    renderer.ResetCameraClippingRange()
    window.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    image = grab.GetOutput()
    w, h, _ = image.GetDimensions()
    rgb = vtk_to_numpy(image.GetPointData().GetScalars()).reshape(h, w, 3)
    window.Finalize()
    return rgb[::-1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory", help="the -output_dir of a flagella run")
    parser.add_argument("--times", help="comma-separated output times in s (default: first, 1/3, 2/3, last)")
    parser.add_argument("--radius", type=float, default=0.04, help="tube radius in um (default 0.04)")
    parser.add_argument("-o", "--output", help="PNG file (default DIRECTORY/snapshots.png)")
    parser.add_argument("--title", help="the figure's title (default: CASE, N^3 grid, from the "
                                        "directory's name and its options.txt)")
    args = parser.parse_args()
    if not os.path.exists(os.path.join(args.directory, "rods.pvd")):
        sys.exit(f"render_snapshots: no {os.path.join(args.directory, 'rods.pvd')}: "
                 f"is {args.directory} the -output_dir of a run?")
    if not os.environ.get("DISPLAY"):
        if shutil.which("xvfb-run") is None:
            sys.exit("render_snapshots: no DISPLAY and no xvfb-run: VTK needs an X display to render")
        os.execvp("xvfb-run", ["xvfb-run", "-a", sys.executable, os.path.abspath(__file__)] + sys.argv[1:])

    rod_entries = flagella_run.read_pvd(os.path.join(args.directory, "rods.pvd"))
    markers_pvd = os.path.join(args.directory, "markers.pvd")
    marker_entries = flagella_run.read_pvd(markers_pvd) if os.path.exists(markers_pvd) else []
    if args.times:
        chosen = [nearest(rod_entries, float(t)) for t in args.times.split(",")]
    else:
        n = len(rod_entries)
        chosen = [rod_entries[round(k * (n - 1) / 3)] for k in range(4)]
    chosen = sorted(set(chosen))
    frames = [(t, read_rods(path),
               read_markers(nearest(marker_entries, t)[1]) if marker_entries else np.zeros((0, 3)))
              for t, path in chosen]

    box = view_box(frames)
    x0, x1, z0, z1 = box
    panel_height = 6.0  # inches
    fig, axes = plt.subplots(1, len(frames), squeeze=False, sharey=True, layout="constrained",
                             figsize=(len(frames) * panel_height * (x1 - x0) / (z1 - z0) + 1.0, panel_height + 0.8))
    for ax, (t, rods, markers) in zip(axes[0], frames):
        ax.imshow(render(rods, markers, box, args.radius), extent=box, interpolation="antialiased")
        ax.set_xlabel(f"x (um)\nt = {t * 1e3:.4g} ms", fontsize=11)
    axes[0][0].set_ylabel("z (um)")
    fig.suptitle(f"{args.title or flagella_run.title(args.directory)}: side view along +y",
                 fontsize=10)
    out = args.output or os.path.join(args.directory, "snapshots.png")
    fig.savefig(out, dpi=100, bbox_inches="tight")
    print(f"render_snapshots: wrote {out}")


if __name__ == "__main__":
    main()
