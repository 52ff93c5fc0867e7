#!/usr/bin/env python3
"""Reads crater's snapshots with VTK itself (vtkXMLPolyDataReader), the library ParaView is
built on, and compares what it sees with the expectations written by tests/test_media_vtk.c.
(The .pvd is ParaView's format, with no reader in VTK: vtk_check.py checks it.) Optional: exits 77 (skipped) when the vtk module is missing
(Debian: apt-get install python3-vtk9, then run it with /usr/bin/python3).

usage: vtk_reader_check.py CASE...
"""
import os
import struct
import sys

try:
    import vtk
except ImportError:
    print("vtk_reader_check: the vtk module is not installed, skipped")
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from vtk_check import parse_expected  # noqa: E402

failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def bits(typ, values):
    return struct.pack("<%d%s" % (len(values), {"Float64": "d", "Float32": "f", "Int64": "q", "Int32": "i"}[typ]),
                       *values)


def array_values(array):
    n, comps = array.GetNumberOfTuples(), array.GetNumberOfComponents()
    return [array.GetComponent(i, c) for i in range(n) for c in range(comps)]


def check_case(case):
    count, expected = parse_expected(case + ".expected")
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(case + ".vtp")
    reader.Update()
    out = reader.GetOutput()
    if reader.GetErrorCode() or out.GetNumberOfPoints() != count:
        fail("%s: VTK read %d points (error code %d), expected %d" % (
            case, out.GetNumberOfPoints(), reader.GetErrorCode(), count))
        return
    if out.GetNumberOfVerts() != count:
        fail("%s: %d vertex cells, expected %d" % (case, out.GetNumberOfVerts(), count))
    for i in range(count):
        cell = out.GetCell(i)
        if cell.GetCellType() != vtk.VTK_VERTEX or cell.GetPointId(0) != i:
            fail("%s: cell %d is not the vertex of point %d" % (case, i, i))
            break
    vtk_types = {"Float64": vtk.VTK_DOUBLE, "Float32": vtk.VTK_FLOAT, "Int64": vtk.VTK_LONG_LONG,
                 "Int32": vtk.VTK_INT}
    for (section, name), (typ, comps, values) in expected.items():
        if section == "points":
            array = out.GetPoints().GetData()
        elif section == "field":
            array = out.GetFieldData().GetArray(name)
        else:
            array = out.GetPointData().GetArray(name)
        if array is None:
            fail("%s: VTK sees no array %s" % (case, name))
            continue
        if array.GetDataType() != vtk_types[typ] or array.GetNumberOfComponents() != comps:
            fail("%s: %s has VTK type %s x%d" % (case, name, array.GetDataTypeAsString(),
                                                 array.GetNumberOfComponents()))
            continue
        got = array_values(array)
        # GetComponent returns doubles: exact for our Float64 and Float32 and for the small
        # integers here
        if not typ.startswith("Float"):
            got = [int(v) for v in got]
        if bits(typ, got) != bits(typ, values):
            fail("%s: VTK reads other values for %s" % (case, name))
    print("%s.vtp: VTK %s reads %d points and %d arrays as written" % (
        case, vtk.vtkVersion.GetVTKVersion(), count, len(expected)))


def main(argv):
    for case in argv[1:]:
        check_case(case)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
