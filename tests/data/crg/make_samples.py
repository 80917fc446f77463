#!/usr/bin/env python3
"""Write the binary OpenCRG samples of tests/data/crg and the shipped example road.

    python3 tests/data/crg/make_samples.py          # from the repository root

* tests/data/crg/binary_krbi.crg: big-endian float32 (KRBI), a phi channel and three
  numbered long sections, non-canonical NaN payloads, no REFERENCE_LINE_END_U, padded to
  a multiple of 80 bytes with NaN records (the reader drops trailing all-NaN records).
* tests/data/crg/binary_kdbi.crg: the same grid as big-endian float64 (KDBI) with
  REFERENCE_LINE_END_U and REFERENCE_LINE_START_Z.
* roads/crg_example.crg: a synthetic 200 m x 4 m ASCII (LRFI) road with a gentle curve,
  a few cm of roughness and a transverse ramp (a 4 cm speed table); its $ROAD_CRG_MODS
  block puts the start of its reference line at the origin.

The expected heights of the binary samples are worked out in tests/road_crg.rs.
"""
import math
import os
import random
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))

NU = 6  # cross sections, u = 0, 0.5, ..., 2.5
PHI = 0.25  # heading of every segment, rad
NAN_A = bytes.fromhex("7fc44007")  # quiet NaN, odd payload
NAN_B = bytes.fromhex("ff9b4005")  # negative signalling NaN


def z(i, k):
    """Grid height of cross section i, long section k (k = 0 rightmost)."""
    return 0.001 * i * (k + 1)


def header(fmt, extra):
    lines = [
        "$CT",
        "binary test sample written by make_samples.py",
        "$ROAD_CRG",
        "REFERENCE_LINE_START_U   = 0.0",
        "REFERENCE_LINE_INCREMENT = 0.5",
        "REFERENCE_LINE_START_X   = 100.0",
        "REFERENCE_LINE_START_Y   = -50.0",
        "REFERENCE_LINE_START_PHI = 0.25",
        "LONG_SECTION_V_RIGHT     = -1.0",
        "LONG_SECTION_V_LEFT      = 1.0     ! increment (1.0) from the borders",
    ] + extra + [
        "$",
        "$KD_Definition",
        "#:" + fmt,
        "U:reference line u,m,0.0,0.5",
        "D:reference line phi,rad",
        "D:long section 1,m",
        "D:long section 2,m",
        "D:long section 3,m",
        "$",
        "$" * 72,
    ]
    return ("\n".join(lines) + "\n").encode("latin-1")


def records(pack, nan_a, nan_b):
    out = b""
    for i in range(NU):
        row = [nan_a if i == 0 else pack(PHI)]  # phi of row 0 is ignored
        for k in range(3):
            if (i, k) == (2, 2):
                row.append(nan_a)
            elif (i, k) == (4, 0):
                row.append(nan_b)
            else:
                row.append(pack(z(i, k)))
        out += b"".join(row)
    return out


def write_binary():
    f32 = lambda x: struct.pack(">f", x)
    data = records(f32, NAN_A, NAN_B)
    pad = (-len(data)) % 80
    data += bytes.fromhex("ffc00000") * (pad // 4)
    with open(os.path.join(HERE, "binary_krbi.crg"), "wb") as f:
        f.write(header("KRBI", []) + data)
    f64 = lambda x: struct.pack(">d", x)
    nan64_a = bytes.fromhex("7ff8000000000001")
    nan64_b = bytes.fromhex("fff4000000000000")
    data = records(f64, nan64_a, nan64_b)
    extra = ["REFERENCE_LINE_END_U     = 2.5", "REFERENCE_LINE_START_Z   = 0.5"]
    with open(os.path.join(HERE, "binary_kdbi.crg"), "wb") as f:
        f.write(header("KDBI", extra) + data)


def field(x):
    s = "%10.7f" % x
    assert len(s) == 10, s
    return s


def write_example():
    du, dv = 0.5, 0.5
    nu = int(200 / du) + 1
    vs = [-2.0 + dv * k for k in range(9)]
    rnd = random.Random(8608)
    # Heading of the segment ending at cross section i: straight 50 m, a gentle left
    # curve (radius 1/0.003 = 333 m) to 0.3 rad at 150 m, straight again.
    def phi(u):
        return 0.003 * min(max(u - 50.0, 0.0), 100.0)

    def ramp(u):
        # 4 cm table across the road from u = 100 m to 110 m with 1 m ramps.
        up = min(max(u - 100.0, 0.0), 1.0)
        down = min(max(111.0 - u, 0.0), 1.0)
        return 0.04 * min(up, down)

    lines = [
        "$CT",
        "Synthetic OpenCRG example road for vsasim (written by",
        "tests/data/crg/make_samples.py): 200 m long, 4 m wide, straight for 50 m,",
        "a gentle left curve (radius 333 m) to 0.3 rad at 150 m, a few cm of",
        "smooth roughness and a 4 cm speed table across the road at 100..111 m.",
        "$",
        "$ROAD_CRG",
        "REFERENCE_LINE_START_U   = 0.0",
        "REFERENCE_LINE_END_U     = 200.0",
        "REFERENCE_LINE_INCREMENT = 0.5",
        "REFERENCE_LINE_START_X   = 0.0",
        "REFERENCE_LINE_START_Y   = 0.0",
        "REFERENCE_LINE_START_PHI = 0.0",
        "REFERENCE_LINE_END_PHI   = 0.3     ! the C library extends the line with 0 if absent",
        "REFERENCE_LINE_START_Z   = 0.0",
        "LONG_SECTION_V_RIGHT     = -2.0",
        "LONG_SECTION_V_LEFT      = 2.0",
        "LONG_SECTION_V_INCREMENT = 0.5",
        "$",
        "$ROAD_CRG_MODS",
        "* Place the start of the reference line (not of the right edge, the library's",
        "* default) at x = y = z = 0, heading +x.",
        "REFPOINT_U_FRACTION      = 0.0",
        "REFPOINT_V               = 0.0",
        "REFPOINT_X               = 0.0",
        "REFPOINT_Y               = 0.0",
        "REFPOINT_Z               = 0.0",
        "REFPOINT_PHI             = 0.0",
        "GRID_NAN_MODE            = 2",
        "$",
        "$KD_Definition",
        "#:LRFI",
        "D:reference line phi,rad",
    ] + ["D:long section %d,m" % (k + 1) for k in range(len(vs))] + [
        "$",
        "$$$$$$$$10$$$$$$$$20$$$$$$$$30$$$$$$$$40$$$$$$$$50$$$$$$$$60$$$$$$$$70$$$$$$$$80",
    ]
    for i in range(nu):
        u = i * du
        vals = ["**unused**" if i == 0 else field(phi(u))]
        for v in vs:
            rough = (0.012 * math.sin(2 * math.pi * u / 23.0 + 0.3 * v)
                     + 0.006 * math.sin(2 * math.pi * u / 7.1 + 1.1 * v + 1.0)
                     + 0.003 * math.sin(2 * math.pi * v / 3.3 + u / 5.0)
                     + rnd.uniform(-0.002, 0.002))
            vals.append(field(rough + ramp(u)))
        for j in range(0, len(vals), 8):
            lines.append("".join(vals[j:j + 8]))
    with open(os.path.join(ROOT, "roads", "crg_example.crg"), "w", newline="\n") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    write_binary()
    write_example()
