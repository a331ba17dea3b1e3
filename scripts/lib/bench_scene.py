#!/usr/bin/env python3
"""The lab bench's geometry for the demo and the end-to-end tests, from the phantom's ground truth.

Frames (METHOD.md): I image, N navigation (the base marker M_B's frame), R robot base, C camera.
The tracker sees M_B and the registration block's marker M_R at fixed camera poses; the block
sits on the patient, so T_NI = T_N_MR T_image_markerR^-1 (true). The robot stands so that the
lamina's outward normal N_d points up (+z_R) and the box centre lies at `--box-centre-robot-mm`.
T_RN (robot base in navigation) is what a hand-eye calibration gives; the registration component
gets it as a parameter and estimates T_NI itself from the tracked block, so the plan carries the
registration's error and the simulator grinds with the true T_RI.

Writes: world.json, the world both simulators share (`lamina sim ur5 --world`, `lamina sim ndi
--world`): the robot's base and the image in the camera frame, the markers on the patient (M_B,
the block's M_R) and on the robot's base (M_RB), the probe's divot and the true bit on the flange;
ndi_scene.json (for `lamina sim ndi --scene`: the tracker's model and noise, the tools it tracks
and how they move: the probe pivots in its divot and touches the burr when the arm stands still);
and bench.json, the truth the report compares the system's estimates with afterwards
(T_robot_tracker, T_robot_image_true and its 16 numbers row-major, T_tracker_image_true). Nothing
in a run reads bench.json or world.json but the simulators.
"""
import argparse
import json
import math


# Plain 4x4 / 3x3 lists: the demo needs no numpy.
def matmul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]


def rigid_inverse(T):
    R = [[T[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(R[i][k] * T[k][3] for k in range(3)) for i in range(3)]
    return [R[0] + [t[0]], R[1] + [t[1]], R[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def eye(n):
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


def quat_to_matrix(w, x, y, z):
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def pose(position, quaternion):
    R = quat_to_matrix(*quaternion)
    return [R[0] + [position[0]], R[1] + [position[1]], R[2] + [position[2]], [0.0, 0.0, 0.0, 1.0]]


def rotation_onto(a, b):
    """Smallest rotation taking vector a onto vector b (Rodrigues)."""
    na, nb = math.sqrt(sum(x * x for x in a)), math.sqrt(sum(x * x for x in b))
    a = [x / na for x in a]
    b = [x / nb for x in b]
    v = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    c = sum(a[i] * b[i] for i in range(3))
    s2 = sum(x * x for x in v)
    if s2 < 1e-24:
        if c > 0:
            return eye(3)
        raise SystemExit("up direction opposite to +z: choose another robot placement")
    vx = [[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]
    vx2 = matmul(vx, vx)
    k = (1 - c) / s2
    return [[eye(3)[i][j] + vx[i][j] + vx2[i][j] * k for j in range(3)] for i in range(3)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ground_truth")
    ap.add_argument("box")
    ap.add_argument("--out-dir", required=True)
    # Under the UR5 simulator's home flange (-487, -109, 432) mm, tool pointing down there too:
    # the bit's tip (181.5 mm out of the flange) is then ~60 mm above the lamina, a short approach.
    ap.add_argument("--box-centre-robot-mm", type=float, nargs=3, default=[-487.0, -109.0, 190.0])
    ap.add_argument("--noise-mm", type=float, default=0.25, help="tracker 3-D RMS position noise")
    ap.add_argument("--seed", type=int, default=7)
    # The bit as it is on the flange: a little off its drawing's (0, 0, 180) mm, as a real one is.
    ap.add_argument("--bit-ball-centre-mm", type=float, nargs=3, default=[0.2, -0.15, 180.4])
    ap.add_argument("--burr-radius-mm", type=float, default=1.5)
    a = ap.parse_args()
    gt = json.load(open(a.ground_truth))
    box = json.load(open(a.box))
    T_image_markerR = gt["registration_block"]["T_image_markerR"]
    up_image = [float(x) for x in gt["up_direction_image"]]

    cam_MB = ([-80.0, 40.0, -1450.0], [0.9659258, 0.0, 0.2588190, 0.0])
    cam_MR = ([60.0, -30.0, -1380.0], [0.9238795, 0.3826834, 0.0, 0.0])
    T_C_MB = pose(*cam_MB)
    T_C_MR = pose(*cam_MR)
    T_N_MR = matmul(rigid_inverse(T_C_MB), T_C_MR)
    T_NI = matmul(T_N_MR, rigid_inverse(T_image_markerR))

    b = box["bounds_mm"]
    centre_box = [[(b[0] + b[1]) / 2], [(b[2] + b[3]) / 2], [(b[4] + b[5]) / 2], [1.0]]
    centre_image = [row[0] for row in matmul(box["T_image_box"], centre_box)[:3]]
    R = rotation_onto(up_image, [0.0, 0.0, 1.0])
    t = [a.box_centre_robot_mm[i] - sum(R[i][k] * centre_image[k] for k in range(3)) for i in range(3)]
    T_RI = [R[0] + [t[0]], R[1] + [t[1]], R[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]
    T_RN = matmul(T_RI, rigid_inverse(T_NI))

    # The tracker: its model, noise and the tools it tracks with their behaviour. Where each
    # marker and the probe's divot are is the world's (world.json), not the tracker's.
    scene = {
        "model": "vicra",
        "noise_mm_rms": a.noise_mm,
        "rotation_noise_deg": 0.03 if a.noise_mm > 0 else 0.0,  # --noise-mm 0: an exact tracker (tests)
        "seed": a.seed,
        "tools": [
            {"tool_id": "M_B"},
            {"tool_id": "M_R"},
            # The probe, pivoted by the surgeon in the world's divot (its tip is what `lamina
            # operator calibrate M_P` must find; nothing else in a run reads it). It touches the
            # burr's edge whenever the arm has stood still for settle_s away from where it first
            # stood (the robot registration's stations).
            {"tool_id": "M_P", "motion": "touch_burr", "tip_in_tool_mm": [0.0, 0.0, -160.0],
             "cone_deg": 25, "twist_deg": 20, "period_s": 6, "settle_s": 0.8, "touch_noise_mm": 0.1},
            {"tool_id": "M_RB", "motion": "robot_mounted"},
        ],
    }
    json.dump(scene, open(f"{a.out_dir}/ndi_scene.json", "w"), indent=1)
    # The world both simulators share: the patient (its image, the base marker M_B clamped to a
    # spinous process, the registration block's marker M_R), the robot (its base, the marker M_RB
    # on it, the bit as it is on the flange) and the probe's divot, all placed in the camera's
    # frame C through the patient's and the robot's poses.
    T_image_MB = rigid_inverse(T_NI)  # T_I_N: M_B is the navigation frame N
    world = {
        "T_camera_robot": matmul(T_C_MB, rigid_inverse(T_RN)),
        "T_camera_image": matmul(T_C_MB, T_NI),
        "bit": {"ball_centre_flange_mm": a.bit_ball_centre_mm, "radius_mm": a.burr_radius_mm},
        "markers": [
            {"tool_id": "M_B", "T_image_marker": T_image_MB},
            {"tool_id": "M_R", "T_image_marker": T_image_markerR},
            {"tool_id": "M_RB", "T_robot_marker": pose([150.0, -200.0, 60.0], [1.0, 0.0, 0.0, 0.0])},
        ],
        "probe_divot_camera_mm": [-40.0, 60.0, -1420.0],
    }
    json.dump(world, open(f"{a.out_dir}/world.json", "w"), indent=1)
    bench = {
        "T_robot_tracker": T_RN,
        "T_robot_image_true": T_RI,
        "T_tracker_image_true": T_NI,
        "T_robot_image_true_row_major": [float(v) for row in T_RI for v in row],
        "box_centre_image_mm": centre_image,
        "box_centre_robot_mm": a.box_centre_robot_mm,
        "bit_ball_centre_flange_mm": a.bit_ball_centre_mm,
    }
    json.dump(bench, open(f"{a.out_dir}/bench.json", "w"), indent=1)


if __name__ == "__main__":
    main()
