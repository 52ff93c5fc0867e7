#!/usr/bin/env python3
"""Reads crater's snapshots with VTK itself (vtkXMLPolyDataReader), the library ParaView is
built on, and compares what it sees with the expectations written by tests/test_media_vtk.c.
(The .pvd is ParaView's format, with no reader in VTK: vtk_check.py checks it.) Optional: exits 77 (skipped) when the vtk module is missing
(Debian: apt-get install python3-vtk9, then run it with /usr/bin/python3).

usage: vtk_reader_check.py CASE...
"""
import math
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
    """case.vtp, or case.pvtp (a list of pieces, read with VTK's parallel reader) when there
    is one, against case.expected"""
    count, expected = parse_expected(case + ".expected")
    pieces = os.path.exists(case + ".pvtp")
    reader = vtk.vtkXMLPPolyDataReader() if pieces else vtk.vtkXMLPolyDataReader()
    reader.SetFileName(case + (".pvtp" if pieces else ".vtp"))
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
    print("%s.%s: VTK %s reads %d points and %d arrays as written" % (
        case, "pvtp" if pieces else "vtp", vtk.vtkVersion.GetVTKVersion(), count, len(expected)))


def read_surface(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode():
        fail("%s: VTK cannot read it" % path)
    out = r.GetOutput()
    points = [out.GetPoint(i) for i in range(out.GetNumberOfPoints())]
    polys = []
    cells = out.GetPolys()
    cells.InitTraversal()
    ids = vtk.vtkIdList()
    while cells.GetNextCell(ids):
        polys.append([ids.GetId(k) for k in range(ids.GetNumberOfIds())])
    return points, polys


def sub(a, b):
    return [a[k] - b[k] for k in range(3)]


def dot(a, b):
    return sum(a[k] * b[k] for k in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def normal(points, poly):
    p0, p1, p2 = (points[i] for i in poly[:3])
    return cross(sub(p1, p0), sub(p2, p0))


def check_geometry():
    """vtk_hammer.vtp and vtk_container.vtp of test_media_vtk.c: a hammer of diameter 0.5 and
    height 0.2 centred at (1, 2, 3), turned 90 degrees about +x (its axis, body z, along world
    -y); a container of diameter 1.2 and height 1.5 on the platen z = 0. Every point lies on
    the cylinder (ring radius or a cap centre, at an end), there are 48 side quads and 48
    triangles per cap, and every face looks outwards (the platen's looks up, into the bed)."""
    points, polys = read_surface("vtk_hammer.vtp")
    c, axis, R, H = (1.0, 2.0, 3.0), (0.0, -1.0, 0.0), 0.25, 0.2
    if len(points) != 98 or len(polys) != 144:
        fail("hammer: %d points, %d polygons, expected 98 and 144" % (len(points), len(polys)))
    for p in points:
        d = sub(p, c)
        along = dot(d, axis)
        radial = math.sqrt(max(0.0, dot(d, d) - along * along))
        if abs(abs(along) - H / 2) > 1e-12 or min(abs(radial - R), radial) > 1e-12:
            fail("hammer: point %r is not on the cylinder (along %g, radial %g)" % (p, along, radial))
            break
    for poly in polys:
        centroid = [sum(points[i][k] for i in poly) / len(poly) for k in range(3)]
        if dot(normal(points, poly), sub(centroid, c)) <= 0:
            fail("hammer: polygon %r faces inwards" % poly)
            break
    points, polys = read_surface("vtk_container.vtp")
    R, H = 0.6, 1.5
    if len(points) != 98 or len(polys) != 96:
        fail("container: %d points, %d polygons, expected 98 and 96" % (len(points), len(polys)))
    for p in points:
        radial = math.hypot(p[0], p[1])
        if min(abs(p[2]), abs(p[2] - H)) > 1e-12 or min(abs(radial - R), radial) > 1e-12:
            fail("container: point %r is not on the cylinder" % (p,))
            break
    for poly in polys:
        n = normal(points, poly)
        centroid = [sum(points[i][k] for i in poly) / len(poly) for k in range(3)]
        out = n[2] if len(poly) == 3 else dot(n, [centroid[0], centroid[1], 0.0])
        if out <= 0:
            fail("container: polygon %r faces the wrong way" % poly)
            break
    print("vtk_hammer.vtp, vtk_container.vtp: read by VTK, on their cylinders, faces outwards")


def check_contact_pieces():
    """vtk_contacts_pieces.pvtp of test_media_vtk.c (a contact network in two pieces) read by
    VTK's parallel reader: the lines, points and cell arrays of vtk_contacts_whole.vtp"""
    def read(path, parallel):
        r = vtk.vtkXMLPPolyDataReader() if parallel else vtk.vtkXMLPolyDataReader()
        r.SetFileName(path)
        r.Update()
        if r.GetErrorCode():
            fail("%s: VTK cannot read it" % path)
        return r.GetOutput()
    a, b = read("vtk_contacts_pieces.pvtp", True), read("vtk_contacts_whole.vtp", False)
    if a.GetNumberOfLines() != 99 or b.GetNumberOfLines() != 99:
        fail("contacts in pieces: %d and %d lines, expected 99" % (a.GetNumberOfLines(), b.GetNumberOfLines()))
        return
    if array_values(a.GetPoints().GetData()) != array_values(b.GetPoints().GetData()):
        fail("contacts in pieces: other points than the whole file's")
    for k in range(99):
        if [a.GetCell(k).GetPointId(e) for e in (0, 1)] != [2 * k, 2 * k + 1]:
            fail("contacts in pieces: line %d does not join points %d and %d" % (k, 2 * k, 2 * k + 1))
            break
    for name in ("id_a", "id_b", "force", "normal_force", "overlap"):
        x, y = a.GetCellData().GetArray(name), b.GetCellData().GetArray(name)
        if x is None or y is None or array_values(x) != array_values(y):
            fail("contacts in pieces: VTK reads other values for %s" % name)
    print("vtk_contacts_pieces.pvtp: VTK reads the 99 contacts of its two pieces as the whole file's")


def main(argv):
    for case in argv[1:]:
        if case == "geometry":
            check_geometry()
        elif case == "contact_pieces":
            check_contact_pieces()
        else:
            check_case(case)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
