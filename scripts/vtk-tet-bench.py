#!/usr/bin/env python3
"""VTK's unstructured-grid volume mappers on the camera and transfer function of a Mural
tetmesh scene (the subset read: image, eye/center/up, fov, near/far, one `tetmesh X.vtk` with
tf lines and tf_unit).  Run under pvpython (Debian ParaView 5.11, VTK 9.2):

  xvfb-run -a -s "-screen 0 1280x1280x24" pvpython scripts/vtk-tet-bench.py SCENE MAPPER FRAMES OUT.png

MAPPER: zsweep (vtkUnstructuredGridVolumeZSweepMapper) or raycast
(vtkUnstructuredGridVolumeRayCastMapper).  Renders one warm-up frame, then FRAMES frames of
the same view, timing Render() (wall clock and the process's CPU time); writes the last frame to OUT.png (RGB over black) and prints
one JSON line."""
import json, os, statistics, sys, time
import vtk


def parse_scene(path):
    s = {"tf": [], "tf_unit": 1.0, "near": 0.1, "far": 100.0, "up": [0, 1, 0],
         "center": [0, 0, 0], "fov": 40.0}
    for line in open(path):
        t = line.split("#")[0].split()
        if not t:
            continue
        k, a = t[0], t[1:]
        if k == "image": s["size"] = (int(a[0]), int(a[1]))
        elif k in ("eye", "center", "up"): s[k] = [float(x) for x in a]
        elif k in ("fov", "near", "far", "tf_unit"): s[k] = float(a[0])
        elif k == "tetmesh": s["mesh"] = a[0]
        elif k == "tf": s["tf"].append([float(x) for x in a])
    return s


def main():
    scene, which, frames, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    s = parse_scene(scene)
    path = s["mesh"] if os.path.isabs(s["mesh"]) else os.path.join(os.path.dirname(scene), s["mesh"])
    rd = vtk.vtkUnstructuredGridReader()
    rd.SetFileName(path)
    rd.Update()
    grid = rd.GetOutput()
    if which == "zsweep":
        m = vtk.vtkUnstructuredGridVolumeZSweepMapper()
    else:
        m = vtk.vtkUnstructuredGridVolumeRayCastMapper()
    m.SetInputData(grid)
    c, o = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    for v, r, g, b, al in s["tf"]:
        c.AddRGBPoint(v, r, g, b)
        o.AddPoint(v, al)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(c)
    prop.SetScalarOpacity(o)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    prop.SetScalarOpacityUnitDistance(s["tf_unit"])
    volume = vtk.vtkVolume()
    volume.SetMapper(m)
    volume.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(volume)
    ren.SetBackground(0, 0, 0)
    rw = vtk.vtkRenderWindow()
    rw.SetOffScreenRendering(1)
    rw.AddRenderer(ren)
    rw.SetSize(*s["size"])
    cam = ren.GetActiveCamera()
    cam.SetFocalPoint(*s["center"])
    cam.SetPosition(*s["eye"])
    cam.SetViewUp(*s["up"])
    cam.SetViewAngle(s["fov"])
    cam.SetClippingRange(s["near"], s["far"])
    rw.Render()                        # warm-up
    times, cpu = [], []
    for _ in range(frames):
        t0, c0 = time.perf_counter(), time.process_time()
        rw.Render()
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(rw)
    w2i.ReadFrontBufferOff()
    w2i.Update()
    wr = vtk.vtkPNGWriter()
    wr.SetFileName(out)
    wr.SetInputConnection(w2i.GetOutputPort())
    wr.Write()
    print(json.dumps({"peer": "vtk-" + which, "vtk": vtk.vtkVersion.GetVTKVersion(),
                      "cells": grid.GetNumberOfCells(), "frames": frames,
                      "median_s": statistics.median(times), "min_s": min(times),
                      "cpu_s": statistics.median(cpu)}))


if __name__ == "__main__":
    main()
