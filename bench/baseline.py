"""Hand-written baseline for the end-to-end benchmark: what a user would write without quatconv.

Does the job of `quatconv convert IN.csv -o OUT.glb --euler XYZ --degrees --fps 30` with the usual
tools: pandas.read_csv, scipy Rotation.from_euler("XYZ", degrees=True), scipy Slerp on a 30 fps grid
from the first to the exact last time, and a GLB written with pygltflib (one node, one LINEAR rotation
channel, float32 times with min/max, float32 sign-continuous quaternions).

Usage: python bench/baseline.py IN.csv OUT.glb [FPS]
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pandas as pd
import pygltflib as g
from scipy.spatial.transform import Rotation, Slerp


def grid(start: float, end: float, fps: float) -> np.ndarray:
    """Frames n / fps strictly inside (start, end), plus start and end exactly."""
    frames = np.arange(math.ceil(start * fps), math.floor(end * fps) + 1, dtype=np.float64) / fps
    margin = 1e-3 / fps
    inside = frames[(frames > start + margin) & (frames < end - margin)]
    return np.concatenate([[start], inside, [end]])


def convert(src: str, dst: str, fps: float = 30.0) -> None:
    """Read Euler XYZ degrees from src, resample with slerp at fps, write a one-node GLB to dst."""
    df = pd.read_csv(src)
    times = df["time"].to_numpy(dtype=np.float64)
    rotations = Rotation.from_euler("XYZ", df[["rx", "ry", "rz"]].to_numpy(dtype=np.float64), degrees=True)
    ts = grid(float(times[0]), float(times[-1]), fps)
    # Sample at the times as stored (float32), as quatconv does, so the two outputs are comparable.
    ts[1:-1] = ts[1:-1].astype(np.float32).astype(np.float64)
    q = Slerp(times, rotations)(ts).as_quat()
    # Sign continuity: flip a key into the hemisphere of the previous one.
    flips = np.einsum("ij,ij->i", q[1:], q[:-1]) < 0
    q[1:][np.cumsum(flips) % 2 == 1] *= -1.0
    t32 = ts.astype("<f4")
    q32 = q.astype("<f4")
    t_bytes, q_bytes = t32.tobytes(), q32.tobytes()
    blob = t_bytes + q_bytes
    doc = g.GLTF2(
        asset=g.Asset(version="2.0", generator="quatconv bench baseline"),
        scene=0,
        scenes=[g.Scene(nodes=[0])],
        nodes=[g.Node(name="node")],
        buffers=[g.Buffer(byteLength=len(blob))],
        bufferViews=[
            g.BufferView(buffer=0, byteOffset=0, byteLength=len(t_bytes)),
            g.BufferView(buffer=0, byteOffset=len(t_bytes), byteLength=len(q_bytes)),
        ],
        accessors=[
            g.Accessor(
                bufferView=0,
                componentType=g.FLOAT,
                count=len(t32),
                type=g.SCALAR,
                min=[float(t32.min())],
                max=[float(t32.max())],
            ),
            g.Accessor(bufferView=1, componentType=g.FLOAT, count=len(q32), type=g.VEC4),
        ],
        animations=[
            g.Animation(
                name="baseline",
                samplers=[g.AnimationSampler(input=0, output=1, interpolation="LINEAR")],
                channels=[
                    g.AnimationChannel(sampler=0, target=g.AnimationChannelTarget(node=0, path="rotation"))
                ],
            )
        ],
    )
    doc.set_binary_blob(blob)
    doc.save_binary(dst)


if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__.strip().splitlines()[-1])
    convert(sys.argv[1], sys.argv[2], float(sys.argv[3]) if len(sys.argv) == 4 else 30.0)
