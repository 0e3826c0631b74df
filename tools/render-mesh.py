"""Renders a mesh file (PLY, OBJ, STL) to a PNG with VTK, off screen (run under xvfb-run).

usage: xvfb-run -a python3 tools/render-mesh.py MESH.ply OUT.png [azimuth elevation]
Coloured by the vertex property "wall" (air pink, under fluid brown) where the reader exposes it.
"""
import sys

sys.path.append("/usr/lib/python3/dist-packages")
import vtk  # noqa: E402

mesh, out = sys.argv[1], sys.argv[2]
azimuth = float(sys.argv[3]) if len(sys.argv) > 3 else 30
elevation = float(sys.argv[4]) if len(sys.argv) > 4 else 20
reader = vtk.vtkPLYReader() if mesh.endswith(".ply") else vtk.vtkOBJReader() if mesh.endswith(".obj") else vtk.vtkSTLReader()
reader.SetFileName(mesh)
reader.Update()
data = reader.GetOutput()
mapper = vtk.vtkPolyDataMapper()
mapper.SetInputData(data)
wall = data.GetPointData().GetArray("wall")
if wall is not None:
    lut = vtk.vtkLookupTable()
    lut.SetNumberOfTableValues(2)
    lut.SetTableValue(0, 0.9, 0.6, 0.55, 1)
    lut.SetTableValue(1, 0.6, 0.42, 0.25, 1)
    lut.Build()
    data.GetPointData().SetActiveScalars("wall")
    mapper.SetLookupTable(lut)
    mapper.SetScalarRange(0, 1)
    mapper.ScalarVisibilityOn()
actor = vtk.vtkActor()
actor.SetMapper(mapper)
renderer = vtk.vtkRenderer()
renderer.AddActor(actor)
renderer.SetBackground(1, 1, 1)
window = vtk.vtkRenderWindow()
window.SetOffScreenRendering(1)
window.AddRenderer(renderer)
window.SetSize(900, 600)
renderer.ResetCamera()
renderer.GetActiveCamera().Azimuth(azimuth)
renderer.GetActiveCamera().Elevation(elevation)
renderer.ResetCameraClippingRange()
window.Render()
grab = vtk.vtkWindowToImageFilter()
grab.SetInput(window)
grab.Update()
writer = vtk.vtkPNGWriter()
writer.SetFileName(out)
writer.SetInputConnection(grab.GetOutputPort())
writer.Write()
print("wrote", out, "with", data.GetNumberOfPoints(), "points and", data.GetNumberOfCells(), "cells")
