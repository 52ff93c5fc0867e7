#!/usr/bin/env python3
"""The contact network files (snapshots/contacts_N.vtp) read by VTK itself, on a state whose
forces are known in closed form: a column of three grains resting on the platen under gravity.
At rest the upper contact carries the weight of the top grain, W = rho 4/3 pi r^3 g, and the
lower one the weight of the two above it, 2 W; the force on the lower grain of each contact
(the first, the lower id) points straight down.

Also checked: each contact is one Lines cell between the centres of its two grains (read
from the grains' own snapshot), the overlap is r_a + r_b - |x_b - x_a| from those centres, and
the .pvd lists contacts_N.vtp as part 3 at the time of snapshot_N.vtp.

usage: test_contacts_vtk.py CRATER SOURCE_DIR   (run with /usr/bin/python3: needs python3-vtk9)
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cratertest as ct  # noqa: E402

try:
    import vtk
except ImportError:
    print("test_contacts_vtk: the vtk module is not installed, skipped")
    sys.exit(77)

RADIUS, DENSITY, GRAVITY = 0.04, 2600.0, 9.8
WEIGHT = DENSITY * 4.0 / 3.0 * math.pi * RADIUS ** 3 * GRAVITY

work = ct.workdir("test_contacts_vtk")
with open(os.path.join(work, "column.csv"), "w") as f:
    f.write("x,y,z,r\n")
    for k in range(3):
        f.write(f"0,0,{RADIUS * (1 + 2 * k)!r},{RADIUS!r}\n")
with open(os.path.join(work, "column.yaml"), "w") as f:
    f.write(f"""name: column
seed: 1
gravity: {GRAVITY}
container: {{diameter: 0.5, height: 0.5}}
particles: {{file: column.csv, density: {DENSITY}, damping: 0.7, friction: 0.5, rolling_friction: 0}}
breakage: {{enabled: false, measure: {{diameter: 0.4}}}}
settle: {{max_time: 0.5}}
tamping: {{blows: 0}}
time: {{duration: 0.3}}
output: {{every: 0.1, snapshot_every: 0.1, settle_every: 0.1, contacts: true}}
""")
out = os.path.join(work, "out")
ct.run(["run", os.path.join(work, "column.yaml"), "-o", out, "--no-render", "--force"])

snaps = os.path.join(out, "snapshots")
pvd = open(os.path.join(snaps, "snapshots.pvd")).read()
listed = re.findall(r'timestep="([^"]+)" group="" part="(\d)" file="([^"]+)"', pvd)
grains = {f[len("snapshot_"):-4]: t for t, part, f in listed if part == "0"}
contacts = {f[len("contacts_"):-4]: t for t, part, f in listed if part == "3"}
ct.check(grains and grains == contacts,
         f"the .pvd lists a contacts_N.vtp (part 3) at the time of every snapshot_N.vtp: {sorted(contacts)}")
last = max(grains, key=int)


def read(path):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    return reader, reader.GetOutput()


reader, grid = read(os.path.join(snaps, f"snapshot_{last}.vtp"))
ids = grid.GetPointData().GetArray("id")
centre = {int(ids.GetTuple1(i)): grid.GetPoint(i) for i in range(grid.GetNumberOfPoints())}
ct.check(sorted(centre) == [0, 1, 2], f"the snapshot holds the three grains: {sorted(centre)}")

reader, net = read(os.path.join(snaps, f"contacts_{last}.vtp"))
ct.check(reader.GetErrorCode() == 0, f"VTK reads contacts_{last}.vtp (error code {reader.GetErrorCode()})")
ct.check(net.GetNumberOfLines() == 2 and net.GetNumberOfCells() == 2 and net.GetNumberOfPoints() == 4,
         f"two contacts, each a Lines cell of its own two points: {net.GetNumberOfLines()} lines, "
         f"{net.GetNumberOfCells()} cells, {net.GetNumberOfPoints()} points")
cd = net.GetCellData()
names = sorted(cd.GetArrayName(i) for i in range(cd.GetNumberOfArrays()))
ct.check(names == ["force", "id_a", "id_b", "normal_force", "overlap"], f"cell arrays: {names}")

expected = {(0, 1): 2.0 * WEIGHT, (1, 2): WEIGHT}
seen = set()
for k in range(net.GetNumberOfCells()):
    cell = net.GetCell(k)
    a, b = int(cd.GetArray("id_a").GetTuple1(k)), int(cd.GetArray("id_b").GetTuple1(k))
    seen.add((a, b))
    ct.check(cell.GetCellType() == vtk.VTK_LINE, f"contact {k} is a VTK_LINE")
    ends = [net.GetPoint(cell.GetPointId(j)) for j in range(2)]
    ct.check(ends[0] == centre.get(a) and ends[1] == centre.get(b),
             f"contact {k} ({a}-{b}) joins the two grains' centres: {ends}")
    if (a, b) not in expected:
        ct.check(False, f"contact {k} joins grains {a} and {b}, not neighbours in the column")
        continue
    want = expected[(a, b)]
    fx, fy, fz = cd.GetArray("force").GetTuple3(k)
    fn = cd.GetArray("normal_force").GetTuple1(k)
    # measured when this was written: |fz + want| / want below 1e-7 (Float32 rounding); the
    # column is at rest to far better than 1e-5 of the weight after 0.8 s with damping 0.7
    ct.check(abs(fz + want) <= 1e-5 * want and math.hypot(fx, fy) <= 1e-6 * want,
             f"force on {a} from {b} = (0, 0, -{want:.6f}) N (the weight above): ({fx:.3g}, {fy:.3g}, {fz:.7f})")
    ct.check(abs(fn - want) <= 1e-5 * want, f"normal force of {a}-{b} = {want:.6f} N: {fn:.7f}")
    xa, xb = centre[a], centre[b]
    overlap = 2 * RADIUS - math.dist(xa, xb)
    got = cd.GetArray("overlap").GetTuple1(k)
    ct.check(overlap > 0 and abs(got - overlap) <= 1e-6 * overlap + 1e-12,
             f"overlap of {a}-{b} = 2 r - |x_b - x_a| = {overlap:.6g} m: {got:.6g}")
ct.check(seen == set(expected), f"the contacts are 0-1 and 1-2: {sorted(seen)}")
ct.finish("test_contacts_vtk")
