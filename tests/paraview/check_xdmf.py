"""pvpython half of `make check-paraview` (tests/paraview/check_paraview.sh).

Usage: pvpython check_xdmf.py SNAPSHOTS_XDMF EXPECTED_JSON FRAME_PNG

Opens the XDMF with every XDMF reader ParaView has (the one OpenDataFile,
i.e. File > Open, picks, and each by name) and checks, at every time step,
the points (one vertex cell per disc, the snapshot's row count), the point
arrays (names and components of docs/hdf5-schema.md), the values (sums of
x, y, velocity, diameter equal the snapshot's) and the time steps (the
snapshots' `time`).  Then renders the last time step as docs/hdf5-schema.md
tells a user to (Point Gaussian, scale by diameter, coloured by velocity x)
to FRAME_PNG (and black on white to FRAME-mask.png) and checks the
picture: not blank, discs covering the area their diameters give, colour
varying across the channel with the field.
Exit code 1 on any failure, with one line per failed check."""
import json
import sys

import numpy as np
from paraview import simple as pv
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOImage import vtkPNGReader

XDMF, EXPECTED, FRAME = sys.argv[1:4]
MASK = FRAME[:-4] + "-mask.png" if FRAME.endswith(".png") else FRAME + "-mask.png"
EXP = json.load(open(EXPECTED))
SNAPS, FIELDS = EXP["snapshots"], EXP["fields"]
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("  FAIL", what)
    return ok


def close(a, b, scale):
    return abs(a - b) <= 1e-9 * max(abs(scale), 1.0)


def leaf(data):
    """The one dataset of the reader's output (composite or not), or None."""
    if not data.IsA("vtkCompositeDataSet"):
        return data
    it = data.NewIterator()
    it.InitTraversal()
    leaves = []
    while not it.IsDoneWithTraversal():
        leaves.append(it.GetCurrentDataObject())
        it.GoToNextItem()
    return leaves[0] if len(leaves) == 1 else None


def check_step(name, reader, t, snap):
    reader.UpdatePipeline(t)
    data = leaf(reader.GetClientSideObject().GetOutputDataObject(0))
    where = f"{name} t={t:.6g} ({snap['file']})"
    if not check(data is not None, f"{where}: not exactly one dataset"):
        return
    n = snap["n_points"]
    check(data.GetNumberOfPoints() == n, f"{where}: {data.GetNumberOfPoints()} points, the snapshot has {n} discs")
    cells = data.GetNumberOfCells()
    conn = vtk_to_numpy(data.GetCells().GetConnectivityArray()) if cells else np.zeros(0)
    offsets = vtk_to_numpy(data.GetCells().GetOffsetsArray()) if cells else np.zeros(0)
    check(cells == n and np.array_equal(conn, np.arange(n)) and np.array_equal(offsets, np.arange(n + 1)),
          f"{where}: {cells} cells, wanted {n} one-point cells, cell i on point i")
    pd = data.GetPointData()
    arrays = {pd.GetArrayName(i): pd.GetArray(i) for i in range(pd.GetNumberOfArrays())}
    check(sorted(arrays) == sorted(FIELDS), f"{where}: point arrays {sorted(arrays)}, documented {sorted(FIELDS)}")
    for field, comps in FIELDS.items():
        if field not in arrays:
            continue
        a = vtk_to_numpy(arrays[field])
        got = 1 if a.ndim == 1 else a.shape[1]
        # the legacy XDMF Reader pads 2-vectors to 3 with z = 0
        check(got == comps or (comps == 2 and got == 3 and not np.any(a[:, 2])),
              f"{where}: {field} has {got} components, documented {comps}")
    xyz = vtk_to_numpy(data.GetPoints().GetData()) if data.GetNumberOfPoints() else np.zeros((0, 3))
    sums = {"sum_x": (xyz[:, 0].sum(), np.abs(xyz[:, 0]).sum()), "sum_y": (xyz[:, 1].sum(), np.abs(xyz[:, 1]).sum())}
    if "velocity" in arrays:
        v = vtk_to_numpy(arrays["velocity"])
        sums.update(sum_vx=(v[:, 0].sum(), np.abs(v[:, :2]).sum()), sum_vy=(v[:, 1].sum(), np.abs(v[:, :2]).sum()))
    if "diameter" in arrays:
        sums["sum_diameter"] = (vtk_to_numpy(arrays["diameter"]).sum(), snap["sum_diameter"])
    for key, (val, scale) in sums.items():  # scale: the sum of magnitudes, for the rounding
        check(close(val, snap[key], scale), f"{where}: {key} {val!r}, the snapshot's {snap[key]!r}")


def check_reader(name, make):
    try:
        reader = make()
        reader.UpdatePipelineInformation()
    except AttributeError as e:  # a reader this ParaView does not have
        print(f"reader {name}: not available ({e})")
        return None
    times = list(reader.TimestepValues)  # a list: expected.py wants at least 3 snapshots
    want = [s["time"] for s in SNAPS]
    before = len(failures)
    if check(len(times) == len(want) and all(close(a, b, b) for a, b in zip(times, want)),
             f"{name}: TimestepValues {times}, the snapshots' times {want}"):
        for t, snap in zip(times, SNAPS):
            check_step(name, reader, t, snap)
    print(f"reader {name} ({reader.GetXMLName()}): {len(times)} time steps, "
          f"{'ok' if len(failures) == before else 'FAILED'}")
    return reader


def render(reader, snap, t):
    """The frame of docs/hdf5-schema.md; returns the world box -> pixel mapping."""
    x0, x1, y0, y1 = snap["box"]
    margin, bar_room = 1.0, 0.35 * (x1 - x0)
    left, right, bottom, top = x0 - margin, x1 + margin + bar_room, y0 - margin, y1 + margin
    height = 800
    width = 2 * round(height * (right - left) / (top - bottom) / 2)
    view = pv.CreateView("RenderView")
    view.ViewSize = [width, height]
    view.OrientationAxesVisibility = 0
    if "UseColorPaletteForBackground" in view.ListProperties():
        view.UseColorPaletteForBackground = 0
    view.Background = [1.0, 1.0, 1.0]
    view.ViewTime = t
    disp = pv.Show(reader, view)
    disp.SetRepresentationType("Point Gaussian")
    disp.ShaderPreset = "Plain circle"
    disp.ScaleByArray = 1
    disp.SetScaleArray = ["POINTS", "diameter"]
    disp.UseScaleFunction = 0  # else the diameters go through a transfer function onto [0, 1]
    disp.GaussianRadius = 0.5  # radius = 0.5 * diameter
    pv.ColorBy(disp, ("POINTS", "velocity", "X"))
    lut = pv.GetColorTransferFunction("velocity")
    lut.RescaleTransferFunction(*snap["vx_range"])
    disp.SetScalarBarVisibility(view, True)
    bar = pv.GetScalarBar(lut, view)
    bar.Title, bar.ComponentTitle = "velocity x", ""
    bar.TitleColor = bar.LabelColor = [0.0, 0.0, 0.0]
    bar.WindowLocation = "Any Location"
    bar.Position = [(x1 + margin + 0.1 * bar_room - left) / (right - left), 0.25]
    bar.ScalarBarLength = 0.5
    bar.RangeLabelFormat = "%.2g"
    pv.Render(view)  # the first render resets the camera: set it afterwards
    view.CameraParallelProjection = 1
    cx, cy = 0.5 * (left + right), 0.5 * (bottom + top)
    view.CameraFocalPoint, view.CameraPosition, view.CameraViewUp = [cx, cy, 0.0], [cx, cy, 100.0], [0.0, 1.0, 0.0]
    view.CameraParallelScale = 0.5 * (top - bottom)
    pv.Render(view)
    pv.SaveScreenshot(FRAME, view, ImageResolution=[width, height])
    disp.SetScalarBarVisibility(view, False)
    pv.ColorBy(disp, None)
    disp.AmbientColor = disp.DiffuseColor = [0.0, 0.0, 0.0]
    pv.Render(view)
    pv.SaveScreenshot(MASK, view, ImageResolution=[width, height])
    px = height / (top - bottom)  # pixels per d
    return width, height, lambda x, y: ((x - left) * px, (y - bottom) * px)


def read_png(path, width, height):
    """(height, width, 3) int RGB, row 0 at the bottom; None when the size is wrong."""
    png = vtkPNGReader()
    png.SetFileName(path)
    png.Update()
    img = png.GetOutput()
    dims = img.GetDimensions()[:2]
    if not check(dims == (width, height), f"{path}: {dims} pixels, asked for {(width, height)}"):
        return None
    return vtk_to_numpy(img.GetPointData().GetScalars())[:, :3].reshape(height, width, 3).astype(int)


def check_frame(width, height, to_px, snap, data):
    rgb, mask = read_png(FRAME, width, height), read_png(MASK, width, height)
    if rgb is None or mask is None:
        return
    fg = np.any(rgb != 255, axis=2)
    check(not fg[0, 0] and not fg[-1, -1], "frame: the corners are not the white background")
    colours = len(np.unique(rgb[fg], axis=0))
    check(fg.mean() > 0.05 and colours >= 16,
          f"frame: {100 * fg.mean():.1f}% of the pixels drawn in {colours} colours (want > 5%, >= 16)")
    (i0, j0), (i1, j1) = (np.round(to_px(*c)).astype(int) for c in (snap["box"][0::2], snap["box"][1::2]))
    # the same frame in black on white: the covered fraction of each pixel is 1 - grey / 255
    cover = np.mean(1 - mask[j0:j1, i0:i1].mean(axis=2) / 255)
    want = snap["disc_area"] / ((snap["box"][1] - snap["box"][0]) * (snap["box"][3] - snap["box"][2]))
    check(abs(cover / want - 1) < 0.03,
          f"frame: discs cover {100 * cover:.1f}% of their box, their diameters give {100 * want:.1f}% "
          "(not drawn at radius = diameter / 2?)")
    # coloured by velocity x: with Cool to Warm, red - blue grows with vx, so it must follow vx across y
    box, rgb_box = fg[j0:j1, i0:i1], rgb[j0:j1, i0:i1]
    warm = rgb_box[box][:, 0] - rgb_box[box][:, 2]
    pts = vtk_to_numpy(data.GetPoints().GetData())
    vx = vtk_to_numpy(data.GetPointData().GetArray("velocity"))[:, 0]
    c_img, c_data = np.corrcoef(np.nonzero(box)[0], warm)[0, 1], np.corrcoef(pts[:, 1], vx)[0, 1]
    check(abs(c_img) > 0.5 and np.sign(c_img) == np.sign(c_data),
          f"frame: colour against height correlates {c_img:.2f}, velocity x against height {c_data:.2f}")
    print(f"frame {FRAME}: {width}x{height}, {100 * fg.mean():.1f}% drawn, {colours} colours, "
          f"discs cover {100 * cover:.1f}% of their box (diameters: {100 * want:.1f}%), "
          f"colour-height correlation {c_img:.2f} (velocity x: {c_data:.2f})")


def main():
    print(f"expected from the HDF5 files: {len(SNAPS)} snapshots, {SNAPS[0]['n_points']} points, "
          f"point arrays {sorted(FIELDS)}")
    opened = check_reader("OpenDataFile", lambda: pv.OpenDataFile(XDMF))
    if not check(opened is not None, f"OpenDataFile({XDMF}) found no reader"):
        sys.exit(1)
    check_reader("Xdmf3ReaderS", lambda: pv.Xdmf3ReaderS(FileName=[XDMF]))
    check_reader("Xdmf3ReaderT", lambda: pv.Xdmf3ReaderT(FileName=[XDMF]))
    check_reader("XDMFReader", lambda: pv.XDMFReader(FileNames=[XDMF]))
    t = opened.TimestepValues[-1]
    opened.UpdatePipeline(t)
    data = leaf(opened.GetClientSideObject().GetOutputDataObject(0))
    width, height, to_px = render(opened, SNAPS[-1], t)
    check_frame(width, height, to_px, SNAPS[-1], data)
    if failures:
        print(f"check_xdmf: {len(failures)} check(s) failed")
        sys.exit(1)
    print("check_xdmf: all checks passed")


main()
