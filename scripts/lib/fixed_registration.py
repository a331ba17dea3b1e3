#!/usr/bin/env python3
"""A fixed, plausible rigid registration for a volume that has no registration block (the real CT).

The robot stands as on the lab bench (scripts/lib/bench_scene.py): the box's +z axis (the lamina's
outward normal N_d) points up (+z_R) and the box centre lies at `--box-centre-robot-mm` (under the
UR5 simulator's home flange). Nothing is measured: this is the true T_robot_image the simulator
grinds with and the plan uses, so the report shows the planner and the grinding model, not a
registration error. Writes REG.json (`T_robot_image`, `registration_id`, `valid`, `stamp_unix_s`
= now, so the planner's age check passes) and prints T_robot_image's 16 numbers row-major.
"""
import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_scene import matmul, rotation_onto  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("box")
    ap.add_argument("--out", required=True)
    ap.add_argument("--box-centre-robot-mm", type=float, nargs=3, default=[-487.0, -109.0, 190.0])
    ap.add_argument("--registration-id", default="fixed-bench-pose")
    a = ap.parse_args()
    box = json.load(open(a.box))
    T = box["T_image_box"]
    b = box["bounds_mm"]
    centre_box = [[(b[0] + b[1]) / 2], [(b[2] + b[3]) / 2], [(b[4] + b[5]) / 2], [1.0]]
    centre_image = [row[0] for row in matmul(T, centre_box)[:3]]
    up_image = [T[r][2] for r in range(3)]  # the box +z axis in frame I
    R = rotation_onto(up_image, [0.0, 0.0, 1.0])
    t = [a.box_centre_robot_mm[i] - sum(R[i][k] * centre_image[k] for k in range(3)) for i in range(3)]
    T_RI = [R[0] + [t[0]], R[1] + [t[1]], R[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]
    reg = {"registration_id": a.registration_id, "valid": True, "stamp_unix_s": time.time(), "T_robot_image": T_RI,
           "note": "fixed bench pose: box +z (lamina normal) -> +z_R, box centre -> %s mm in R; not measured" % a.box_centre_robot_mm}
    json.dump(reg, open(a.out, "w"), indent=1)
    print(" ".join(repr(float(v)) for row in T_RI for v in row))


if __name__ == "__main__":
    main()
