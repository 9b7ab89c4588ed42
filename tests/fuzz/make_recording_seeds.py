#!/usr/bin/env python3
"""Seed inputs for recording_fuzz: frames.json, a NUL byte, then a depth PNG.

Usage: make_recording_seeds.py OUT_DIR [TUM_FOLDER]
Writes small synthetic seeds (8x6, written here with zlib) and, when a TUM
RGB-D folder is given, one seed with its first real depth PNG (640x480).
Seeds are made at test time in the build tree; nothing large is committed.
"""
import json
import os
import struct
import sys
import zlib


def png_16bit_grey(width, height, value):
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)
    rows = b"".join(b"\x00" + struct.pack(">H", value) * width for _ in range(height))
    header = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def frames_json(width, height, fx, cx, cy, frames=1):
    identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    camera = {"width": width, "height": height, "fx": fx, "fy": fx, "cx": cx, "cy": cy,
              "distortion": [0.0973, -0.2822, 0.0003, 0.0009, 0.1059], "min_range_m": 0.5, "max_range_m": 4.5}
    entries = [{"index": i, "timestamp": i / 30.0, "depth": "depth/%06d.png" % i, "rgb": "rgb/%06d.png" % i,
                "camera": camera, "robot_T_camera": identity, "world_T_robot": identity if i % 2 == 0 else None}
               for i in range(frames)]
    return json.dumps({"format": "wpca-recording-1", "frames": entries}, indent=1).encode()


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    seeds = {
        "small_one_frame": frames_json(8, 6, 10.0, 4.0, 3.0) + b"\0" + png_16bit_grey(8, 6, 1500),
        "small_two_frames": frames_json(8, 6, 10.0, 4.0, 3.0, 2) + b"\0" + png_16bit_grey(8, 6, 0),
        "size_mismatch": frames_json(8, 6, 10.0, 4.0, 3.0) + b"\0" + png_16bit_grey(6, 8, 1500),
        "json_only": frames_json(512, 424, 362.3, 260.1, 205.9),
    }
    if len(sys.argv) > 2:
        folder = sys.argv[2]
        listing = os.path.join(folder, "depth.txt")
        if os.path.exists(listing):
            with open(listing) as f:
                names = [line.split()[1] for line in f if line.strip() and not line.startswith("#")]
            if names:
                with open(os.path.join(folder, names[0]), "rb") as f:
                    seeds["tum_first_depth"] = frames_json(640, 480, 525.0, 319.5, 239.5) + b"\0" + f.read()
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
