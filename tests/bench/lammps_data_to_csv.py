#!/usr/bin/env python3
"""Convert the Atoms section of a LAMMPS data file (atom_style sphere) to crater's packing CSV.

    lammps_data_to_csv.py bed.data bed.csv

LAMMPS writes sphere atoms as "id type diameter density x y z [ix iy iz]". The CSV is
"x,y,z,r" with r = diameter / 2, one line per atom sorted by id (so the file does not depend
on how many ranks wrote the data). Comments (# ...), blank lines, the "Atoms # sphere" style
hint, image flags and the other sections (Velocities, ...) are all tolerated; the atom count
is checked against the header's "N atoms" line. Standard library only.
"""
import os
import re
import sys

# Section keywords a data file can contain (the first word of a section's header line).
SECTIONS = {
    "Atoms", "Velocities", "Masses", "Ellipsoids", "Lines", "Triangles", "Bodies", "Bonds",
    "Angles", "Dihedrals", "Impropers", "Pair", "PairIJ", "Bond", "Angle", "Dihedral",
    "Improper", "BondBond", "BondAngle", "MiddleBondTorsion", "EndBondTorsion",
    "AngleTorsion", "AngleAngleTorsion", "BondBond13", "AngleAngle",
}


def fail(msg):
    sys.stderr.write("lammps_data_to_csv: %s\n" % msg)
    sys.exit(1)


def convert(data_path, csv_path):
    try:
        with open(data_path, "r", encoding="utf-8", errors="replace") as f:
            lines = f.readlines()
    except OSError as e:
        fail("%s: cannot read: %s" % (data_path, e.strerror))
    if not lines:
        fail("%s: empty file" % data_path)

    declared = None
    section = None  # name of the section being read (None = header)
    atoms = []  # (id, x, y, z, r)
    seen_atoms = False
    # line 1 of a data file is always a free-form title, skipped
    for no, raw in enumerate(lines[1:], start=2):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        words = text.split()
        if words[0] in SECTIONS and not re.match(r"^[-+0-9.]", words[0]):
            section = words[0]
            if section == "Atoms":
                if seen_atoms:
                    fail("%s:%d: a second Atoms section" % (data_path, no))
                seen_atoms = True
                hint = raw.split("#", 1)[1].strip() if "#" in raw else ""
                if hint and hint.split()[0] != "sphere":
                    fail("%s:%d: atom style '%s', expected sphere "
                         "(id type diameter density x y z)" % (data_path, no, hint))
            continue
        if section is None:
            m = re.match(r"^(\d+)\s+atoms$", text)
            if m:
                declared = int(m.group(1))
            continue
        if section != "Atoms":
            continue
        if len(words) not in (7, 10):
            fail("%s:%d: expected 7 or 10 columns in Atoms "
                 "(id type diameter density x y z [ix iy iz]), got %d" % (data_path, no, len(words)))
        try:
            aid = int(words[0])
            diameter, x, y, z = (float(w) for w in (words[2], words[4], words[5], words[6]))
        except ValueError:
            fail("%s:%d: not a number in: %s" % (data_path, no, text))
        if not diameter > 0.0:
            fail("%s:%d: atom %d has diameter %g (point particles cannot be converted)"
                 % (data_path, no, aid, diameter))
        atoms.append((aid, x, y, z, 0.5 * diameter))

    if not seen_atoms:
        fail("%s: no Atoms section" % data_path)
    if declared is not None and declared != len(atoms):
        fail("%s: header declares %d atoms, Atoms section has %d" % (data_path, declared, len(atoms)))
    atoms.sort()
    for a, b in zip(atoms, atoms[1:]):
        if a[0] == b[0]:
            fail("%s: atom id %d appears twice" % (data_path, a[0]))

    tmp = csv_path + ".tmp"
    with open(tmp, "w", encoding="ascii") as out:
        out.write("x,y,z,r\n")
        for _, x, y, z, r in atoms:
            out.write("%r,%r,%r,%r\n" % (x, y, z, r))
    os.replace(tmp, csv_path)
    return len(atoms)


def main(argv):
    if len(argv) != 3 or argv[1] in ("-h", "--help"):
        sys.stderr.write("usage: lammps_data_to_csv.py DATA CSV\n")
        sys.exit(0 if len(argv) == 2 and argv[1] in ("-h", "--help") else 2)
    n = convert(argv[1], argv[2])
    sys.stderr.write("lammps_data_to_csv: %d atoms -> %s\n" % (n, argv[2]))


if __name__ == "__main__":
    main(sys.argv)
