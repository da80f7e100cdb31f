"""Write the body-tracker fixtures of this folder from the real Kinect V2 capture in ``../kinect_csv``.

Run from the repository root: ``.venv/bin/python tests/data/trackers/make_fixtures.py``. Deterministic.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from perception.streams.k4abt import K4ABT_JOINTS, K4ABT_TO_KINECT
from perception.streams.kinect_csv import read_kinect_csv_arrays
from perception.streams.mediapipe_pose import MEDIAPIPE_LANDMARKS
from perception.thesis import KINECT_JOINTS

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent / "kinect_csv" / "Ges01_wavehand.csv"
N_FRAMES = 60  # the first 2 s
J = {n: i for i, n in enumerate(KINECT_JOINTS)}


def kinect_frames() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rec = read_kinect_csv_arrays(SOURCE)
    return rec.ticks[:N_FRAMES], rec.xyz[:N_FRAMES], rec.state[:N_FRAMES]


def write_k4abt(path: Path) -> None:
    """The capture as the k4abt offline processor would write it (mm, depth camera axes: x right, y down)."""
    ticks, xyz, state = kinect_frames()
    frames = []
    for f in range(N_FRAMES):
        k = xyz[f] * np.array([-1000.0, -1000.0, 1000.0])  # Kinect V2 (x left, y up, m) -> depth camera (mm)
        pos = np.zeros((32, 3))
        conf = np.zeros(32, dtype=int)
        for kin, src in K4ABT_TO_KINECT.items():
            pos[K4ABT_JOINTS.index(src)] = k[J[kin]]
            conf[K4ABT_JOINTS.index(src)] = int(state[f, J[kin]])  # 2 tracked -> MEDIUM, 1 inferred -> LOW
        head, chest = k[J["Head"]], k[J["SpineShoulder"]]
        lateral = k[J["ShoulderLeft"]] - k[J["ShoulderRight"]]
        lateral /= np.linalg.norm(lateral)
        toward_sensor = np.array([0.0, 0.0, -1.0])
        extra = {
            "CLAVICLE_LEFT": (chest + k[J["ShoulderLeft"]]) / 2,
            "CLAVICLE_RIGHT": (chest + k[J["ShoulderRight"]]) / 2,
            "NOSE": head + 80 * toward_sensor,
            "EYE_LEFT": head + 70 * toward_sensor + 30 * lateral - [0, 30, 0],
            "EYE_RIGHT": head + 70 * toward_sensor - 30 * lateral - [0, 30, 0],
            "EAR_LEFT": head + 70 * lateral,
            "EAR_RIGHT": head - 70 * lateral,
        }
        for name, p in extra.items():
            pos[K4ABT_JOINTS.index(name)] = p
            conf[K4ABT_JOINTS.index(name)] = 2
        body = {
            "body_id": 1,
            "confidence_levels": conf.tolist(),
            "joint_orientations": [[1.0, 0.0, 0.0, 0.0]] * 32,
            "joint_positions": [[round(float(v), 1) for v in p] for p in pos],
        }
        usec = int((ticks[f] - ticks[0]) // 10) + 1_066_711  # device time starts anywhere
        frames.append({"bodies": [body], "frame_id": f, "num_bodies": 1, "timestamp_usec": usec})
    doc = {
        "bone_list": [["SPINE_CHEST", "SPINE_NAVEL"], ["SPINE_NAVEL", "PELVIS"]],
        "frames": frames,
        "joint_names": list(K4ABT_JOINTS),
        "k4abt_sdk_version": "1.1.2",
        "source_file": "Ges01_wavehand.mkv",
    }
    path.write_text(json.dumps(doc, separators=(",", ":")) + "\n", encoding="utf-8")


def mediapipe_landmarks() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """World landmarks (T, 33, 3) in MediaPipe axes (hip-centred, x right, y down), visibility, time [ms]."""
    ticks, xyz, _ = kinect_frames()
    lm = np.zeros((N_FRAMES, 33, 3))
    vis = np.full((N_FRAMES, 33), 0.98)
    idx = {n: i for i, n in enumerate(MEDIAPIPE_LANDMARKS)}
    for f in range(N_FRAMES):
        k = xyz[f]
        for side, s in (("left", "Left"), ("right", "Right")):
            for mp, kin in (
                ("shoulder", "Shoulder"),
                ("elbow", "Elbow"),
                ("wrist", "Wrist"),
                ("hip", "Hip"),
                ("knee", "Knee"),
                ("ankle", "Ankle"),
                ("foot_index", "Foot"),
                ("thumb", "Thumb"),
            ):
                lm[f, idx[f"{side}_{mp}"]] = k[J[f"{kin}{s}"]]
            wrist, hand = k[J[f"Wrist{s}"]], k[J[f"Hand{s}"]]
            across = np.cross(hand - wrist, [0.0, 0.0, 1.0])
            across *= 0.02 / max(np.linalg.norm(across), 1e-9)
            knuckles = 2 * hand - wrist  # so that the palm centre (wrist/2 + knuckles/2) is Kinect's hand
            lm[f, idx[f"{side}_index"]] = knuckles + across
            lm[f, idx[f"{side}_pinky"]] = knuckles - across
            lm[f, idx[f"{side}_heel"]] = k[J[f"Ankle{s}"]] + [0.0, -0.05, 0.05]
        head = k[J["Head"]]
        lateral = k[J["ShoulderLeft"]] - k[J["ShoulderRight"]]
        lateral /= np.linalg.norm(lateral)
        fwd = np.array([0.0, 0.0, -0.09])
        for name, p in {
            "left_ear": head + 0.07 * lateral,
            "right_ear": head - 0.07 * lateral,
            "nose": head + fwd,
            "left_eye": head + fwd + 0.03 * lateral + [0, 0.03, 0],
            "right_eye": head + fwd - 0.03 * lateral + [0, 0.03, 0],
            "left_eye_inner": head + fwd + 0.015 * lateral + [0, 0.03, 0],
            "right_eye_inner": head + fwd - 0.015 * lateral + [0, 0.03, 0],
            "left_eye_outer": head + fwd + 0.045 * lateral + [0, 0.03, 0],
            "right_eye_outer": head + fwd - 0.045 * lateral + [0, 0.03, 0],
            "mouth_left": head + fwd + 0.025 * lateral - [0, 0.05, 0],
            "mouth_right": head + fwd - 0.025 * lateral - [0, 0.05, 0],
        }.items():
            lm[f, idx[name]] = p
        hips = (lm[f, idx["left_hip"]] + lm[f, idx["right_hip"]]) / 2
        lm[f] = (lm[f] - hips) * [-1.0, -1.0, 1.0]  # hip-centred; Kinect (x left, y up) -> image axes
    vis[:, idx["left_ankle"] :] = 0.35  # feet at the image's edge: low visibility (inferred joints)
    t_ms = np.rint((ticks - ticks[0]) / 10_000.0).astype(int)
    return lm, vis, t_ms


def write_mediapipe_json(path: Path) -> None:
    """The Tasks API result per frame, as a list of {timestamp_ms, pose_world_landmarks: [[33 landmarks]]}."""
    lm, vis, t_ms = mediapipe_landmarks()
    frames = []
    for f in range(N_FRAMES):
        pose = [
            {
                "x": round(float(x), 5),
                "y": round(float(y), 5),
                "z": round(float(z), 5),
                "visibility": float(vis[f, i]),
                "presence": 0.99,
            }
            for i, (x, y, z) in enumerate(lm[f])
        ]
        frames.append({"timestamp_ms": int(t_ms[f]), "pose_world_landmarks": [pose]})
    frames.insert(
        10, {"timestamp_ms": int(t_ms[9]) + 5, "pose_world_landmarks": []}
    )  # a frame without a pose
    path.write_text(json.dumps(frames, separators=(",", ":")) + "\n", encoding="utf-8")


def write_mediapipe_csv(path: Path) -> None:
    """One row per frame: frame, timestamp_ms, then x_i, y_i, z_i, visibility_i for i = 0..32."""
    lm, vis, t_ms = mediapipe_landmarks()
    header = ["frame", "timestamp_ms"]
    for i in range(33):
        header += [f"x_{i}", f"y_{i}", f"z_{i}", f"visibility_{i}"]
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for f in range(N_FRAMES):
            row = [f, int(t_ms[f])]
            for i in range(33):
                row += [f"{lm[f, i, 0]:.5f}", f"{lm[f, i, 1]:.5f}", f"{lm[f, i, 2]:.5f}", f"{vis[f, i]:.2f}"]
            w.writerow(row)


if __name__ == "__main__":
    write_k4abt(HERE / "k4abt_wavehand.json")
    write_mediapipe_json(HERE / "mediapipe_wavehand.json")
    write_mediapipe_csv(HERE / "mediapipe_wavehand.csv")
