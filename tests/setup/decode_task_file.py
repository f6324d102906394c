#!/usr/bin/env python3
"""An independent reader of vforce's task file (format VFTC 1, documented in
firmware/include/vforce/app/task_config_file.hpp), written from the layout alone with Python's
struct and zlib: it checks the magic, the version, the sizes and the CRC-32, and prints

  header <version> <joints> <features> <fingerprint> <values> <points>
  value <the 8 bytes as binary64, repr> <the 8 bytes as int64>     (one line per value)
  point <u_px repr> <v_px repr>                                    (one line per path point)

Exit status 1 with a message on stderr for a file that is not a good task file."""
import struct
import sys
import zlib


def main(path):
    data = open(path, "rb").read()
    if len(data) < 26:
        sys.exit("too short")
    magic, version, joints, features, fingerprint, values, points = struct.unpack_from("<4sHHHIII", data, 0)
    if magic != b"VFTC":
        sys.exit("bad magic %r" % magic)
    if version != 1:
        sys.exit("version %d" % version)
    size = 22 + 8 * values + 16 * points + 4
    if len(data) != size:
        sys.exit("size %d, the header says %d" % (len(data), size))
    (crc,) = struct.unpack_from("<I", data, size - 4)
    if zlib.crc32(data[: size - 4]) & 0xFFFFFFFF != crc:
        sys.exit("CRC-32 mismatch")
    print("header", version, joints, features, fingerprint, values, points)
    for i in range(values):
        (real,) = struct.unpack_from("<d", data, 22 + 8 * i)
        (integer,) = struct.unpack_from("<q", data, 22 + 8 * i)
        print("value", repr(real), integer)
    for p in range(points):
        u, v = struct.unpack_from("<dd", data, 22 + 8 * values + 16 * p)
        print("point", repr(u), repr(v))


if __name__ == "__main__":
    main(sys.argv[1])
