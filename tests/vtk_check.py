#!/usr/bin/env python3
"""Independent check of crater's VTK snapshots, with the Python standard library only.

usage: vtk_check.py [--pvd FILE.pvd FILE.expected] CASE...

For each CASE, reads CASE.vtp and CASE.expected (written by tests/test_media_vtk.c: one line
per array, "section name type components values...", doubles as C's %a hex floats, so exact)
and checks, following the VTK XML file format rather than crater's reader:
  - the XML part parses; VTKFile is PolyData, version 1.0, header_type UInt64;
  - default layout: compressor vtkZLibDataCompressor; the AppendedData section is raw and
    starts with '_'; every DataArray's compressed block header is [nblocks][block size]
    [last partial block size, 0 when full][compressed sizes...], the blocks inflate (zlib) to
    exactly those sizes, and the arrays tile the appended data with no gap or overlap, the
    last one ending at the closing </AppendedData>;
  - OVITO layout (no AppendedData): what OVITO's VTP particle importer demands: no
    compressor, LittleEndian, zero lines/strips/polys, NumberOfVerts = NumberOfPoints, every
    array format="binary" whose base64 decodes to [UInt64 byte count][exactly that many bytes];
  - the Piece has NumberOfPoints = NumberOfVerts = count, and the Verts cells are one vertex
    per point (connectivity 0..n-1, offsets 1..n);
  - every array's values are bit-identical to the expectations, speed = |velocity|, and the
    FieldData TimeValue (what ParaView reads as the time) equals time.
With --pvd, checks the collection: VTKFile type Collection, one DataSet per expected line
with the same timestep (bit-exact after parsing the decimal) and file name.
Exits 0 when everything holds, 1 otherwise, printing each failure.
"""
import base64
import math
import struct
import sys
import xml.etree.ElementTree as ET
import zlib

TYPES = {"Float64": ("d", 8), "Float32": ("f", 4), "Int64": ("q", 8), "Int32": ("i", 4)}
failures = []


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg)


def parse_expected(path):
    count, arrays = None, {}
    with open(path) as f:
        for line in f:
            words = line.split()
            if words[0] == "count":
                count = int(words[1])
                continue
            section, name, typ, comps = words[0], words[1], words[2], int(words[3])
            conv = float.fromhex if typ.startswith("Float") else int
            arrays[(section, name)] = (typ, comps, [conv(w) for w in words[4:]])
    return count, arrays


def pack(typ, values):
    code, _ = TYPES[typ]
    return struct.pack("<%d%s" % (len(values), code), *values)


def decode(raw, offset, nbytes, label):
    """Decodes one appended, zlib-compressed array; returns (bytes, encoded length)."""
    nblocks, block, last = struct.unpack_from("<3Q", raw, offset)
    sizes = struct.unpack_from("<%dQ" % nblocks, raw, offset + 24)
    full = nbytes // block if block else 0
    want_nblocks = full + (1 if nbytes % block else 0)
    if nblocks != want_nblocks or last != nbytes % block:
        fail("%s: header [%d][%d][%d] for %d bytes" % (label, nblocks, block, last, nbytes))
    out, at = bytearray(), offset + 24 + 8 * nblocks
    for b, size in enumerate(sizes):
        d = zlib.decompressobj()
        chunk = d.decompress(raw[at:at + size])
        if not d.eof or d.unused_data:
            fail("%s: block %d is not exactly one zlib stream of %d bytes" % (label, b, size))
        expected = block if (b + 1 < nblocks or last == 0) else last
        if len(chunk) != expected:
            fail("%s: block %d inflates to %d bytes, header says %d" % (label, b, len(chunk),
                                                                        expected))
        out += chunk
        at += size
    if len(out) != nbytes:
        fail("%s: %d bytes decoded, expected %d" % (label, len(out), nbytes))
    return bytes(out), at - offset


def decode_inline(text, nbytes, label):
    """Decodes one inline format="binary" array (uncompressed): base64 of [UInt64 n][n bytes]."""
    raw = base64.b64decode("".join(text.split()), validate=True)
    if len(raw) < 8 or struct.unpack_from("<Q", raw)[0] != len(raw) - 8 or len(raw) - 8 != nbytes:
        fail("%s: inline array of %d bytes, expected 8 + %d" % (label, len(raw), nbytes))
    return raw[8:]


def check_vtp(case):
    count, expected = parse_expected(case + ".expected")
    data = open(case + ".vtp", "rb").read()
    if b"<AppendedData" not in data:
        return check_vtp_inline(case, count, expected, data)
    start = data.index(b"<AppendedData")
    underscore = data.index(b"_", start)
    base = underscore + 1
    root = ET.fromstring(data[:start] + b"</VTKFile>")
    appended = ET.fromstring(data[start:data.index(b">", start) + 1] + b"</AppendedData>")
    for key, want in (("type", "PolyData"), ("version", "1.0"), ("header_type", "UInt64"),
                      ("compressor", "vtkZLibDataCompressor"),
                      ("byte_order", "LittleEndian" if sys.byteorder == "little" else "BigEndian")):
        if root.get(key) != want:
            fail("%s: VTKFile %s=%r, expected %r" % (case, key, root.get(key), want))
    if appended.get("encoding") != "raw":
        fail("%s: AppendedData encoding %r" % (case, appended.get("encoding")))
    if not data[start:underscore].rstrip().endswith(b">"):
        fail("%s: stray bytes before '_'" % case)
    closing = data.rindex(b"</AppendedData>")

    piece = root.find("PolyData/Piece")
    for key in ("NumberOfPoints", "NumberOfVerts"):
        if int(piece.get(key)) != count:
            fail("%s: %s=%s, expected %d" % (case, key, piece.get(key), count))

    sections = {"field": root.find("PolyData/FieldData"), "pointdata": piece.find("PointData"),
                "points": piece.find("Points"), "verts": piece.find("Verts")}
    decoded, spans = {}, []
    for section, element in sections.items():
        for array in element.findall("DataArray"):
            name, typ = array.get("Name"), array.get("type")
            comps = int(array.get("NumberOfComponents", "1"))
            tuples = int(array.get("NumberOfTuples")) if section == "field" else count
            if array.get("format") != "appended" or typ not in TYPES:
                fail("%s: %s: format %s type %s" % (case, name, array.get("format"), typ))
                continue
            offset = int(array.get("offset"))
            nbytes = tuples * comps * TYPES[typ][1]
            raw, length = decode(data, base + offset, nbytes, "%s: %s" % (case, name))
            spans.append((offset, length, name))
            code = "<%d%s" % (tuples * comps, TYPES[typ][0])
            decoded[(section, name)] = (typ, comps, raw, list(struct.unpack(code, raw)))

    # the arrays tile the appended data exactly
    spans.sort()
    at = 0
    for offset, length, name in spans:
        if offset != at:
            fail("%s: array %s at offset %d, previous one ended at %d" % (case, name, offset, at))
        at = offset + length
    if base + at != data.rindex(b"\n", 0, closing):
        fail("%s: appended data ends at %d, </AppendedData> line at %d" % (case, base + at,
                                                                           closing))

    compare(case, count, expected, decoded)


def check_vtp_inline(case, count, expected, data):
    root = ET.fromstring(data)
    # the conditions of OVITO's ParaViewVTPParticleImporter, one by one
    if root.get("type") != "PolyData" or root.get("byte_order") != "LittleEndian":
        fail("%s: OVITO wants a LittleEndian PolyData file" % case)
    if root.get("compressor", "") != "":
        fail("%s: OVITO rejects compressed arrays (compressor=%r)" % (case, root.get("compressor")))
    if root.get("version") != "1.0" or root.get("header_type") != "UInt64":
        fail("%s: version %r header_type %r" % (case, root.get("version"), root.get("header_type")))
    piece = root.find("PolyData/Piece")
    if any(int(piece.get(k)) != 0 for k in ("NumberOfLines", "NumberOfStrips", "NumberOfPolys")):
        fail("%s: OVITO wants vertices only" % case)
    if int(piece.get("NumberOfPoints")) != count or int(piece.get("NumberOfVerts")) != count:
        fail("%s: NumberOfPoints/NumberOfVerts differ from %d" % (case, count))
    sections = {"field": root.find("PolyData/FieldData"), "pointdata": piece.find("PointData"),
                "points": piece.find("Points"), "verts": piece.find("Verts")}
    decoded = {}
    for section, element in sections.items():
        for array in element.findall("DataArray"):
            name, typ = array.get("Name"), array.get("type")
            comps = int(array.get("NumberOfComponents", "1"))
            tuples = int(array.get("NumberOfTuples")) if section == "field" else count
            if array.get("format") != "binary" or typ not in TYPES:
                fail("%s: %s: format %s type %s (OVITO reads only ascii or binary)" % (
                    case, name, array.get("format"), typ))
                continue
            nbytes = tuples * comps * TYPES[typ][1]
            raw = decode_inline(array.text or "", nbytes, "%s: %s" % (case, name))
            code = "<%d%s" % (len(raw) // TYPES[typ][1], TYPES[typ][0])
            decoded[(section, name)] = (typ, comps, raw, list(struct.unpack(code, raw)))
    compare(case, count, expected, decoded)


def compare(case, count, expected, decoded):
    for key, (typ, comps, values) in expected.items():
        if key not in decoded:
            fail("%s: array %s missing" % (case, key[1]))
            continue
        got_typ, got_comps, raw, _ = decoded[key]
        if (got_typ, got_comps) != (typ, comps):
            fail("%s: %s is %s x%d, expected %s x%d" % (case, key[1], got_typ, got_comps, typ,
                                                        comps))
        elif raw != pack(typ, values):
            fail("%s: %s values differ from the expectations" % (case, key[1]))

    verts = decoded.get(("verts", "connectivity")), decoded.get(("verts", "offsets"))
    if not all(verts) or verts[0][3] != list(range(count)) or \
            verts[1][3] != list(range(1, count + 1)):
        fail("%s: Verts are not one vertex cell per point" % case)
    velocity = decoded[("pointdata", "velocity")][3]
    # speed is a Float32 of |velocity|: within half a float's unit in the last place
    speed = decoded.get(("pointdata", "speed"), (None, None, None, []))[3]
    if len(speed) != count or any(
            abs(s - math.sqrt(sum(c * c for c in velocity[3 * i:3 * i + 3]))) > 2.0 ** -24 * s
            for i, s in enumerate(speed)):
        fail("%s: speed is not |velocity|" % case)
    if decoded[("field", "TimeValue")][2] != decoded[("field", "time")][2]:
        fail("%s: TimeValue differs from time" % case)
    print("%s.vtp: %d points, %d arrays checked" % (case, count, len(decoded)))


def check_pvd(pvd, expected_path):
    root = ET.parse(pvd).getroot()
    if root.get("type") != "Collection":
        fail("%s: VTKFile type %r" % (pvd, root.get("type")))
    datasets = root.findall("Collection/DataSet")
    with open(expected_path) as f:
        expected = [line.rstrip("\n").split(" ", 1) for line in f]
    if len(datasets) != len(expected):
        fail("%s: %d DataSets, expected %d" % (pvd, len(datasets), len(expected)))
    for ds, (t, name) in zip(datasets, expected):
        if float(ds.get("timestep")) != float.fromhex(t) or ds.get("file") != name:
            fail("%s: DataSet %r at %r, expected %r at %r" % (pvd, ds.get("file"),
                                                              ds.get("timestep"), name,
                                                              float.fromhex(t)))
    print("%s: %d datasets checked" % (pvd, len(datasets)))


def main(argv):
    args = argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else 2
    if args[0] == "--pvd":
        check_pvd(args[1], args[2])
        args = args[3:]
    for case in args:
        try:
            check_vtp(case)
        except (OSError, ValueError, KeyError, AttributeError, TypeError, struct.error,
                zlib.error, ET.ParseError, base64.binascii.Error) as e:
            fail("%s: %s: %s" % (case, type(e).__name__, e))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
