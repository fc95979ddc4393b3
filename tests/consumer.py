"""three.js as a real consumer: play a glTF file in three's GLTFLoader + AnimationMixer (tests/consumers/
play.js, one Node process per session) and compare every animated node with quatconv's own sampler.

quatconv's side reads the same file with quatconv.io.gltf.reader.read_gltf and samples each track with
quatconv.core.interpolate.sample. Both are asked for the same times: every key time (as the file stores it, in
float32), the midpoint of each pair of neighbouring keys, a third of the way along, and times before the
first key and after the last (both clamp). How three.js treats them: a time exactly on a key gives that
key's value (its Interpolant takes t_k <= t < t_k+1, so alpha is 0 there, and slerpFlat returns the first
quaternion for alpha 0); outside the keys it copies the first or last value; STEP (InterpolateDiscrete)
copies the value of the key at or before t; LINEAR rotations use slerpFlat on the short arc; CUBICSPLINE
uses GLTFLoader's own GLTFCubicSplineInterpolant (tangents times the key spacing, quaternions normalized),
whose results pass through float32 buffers.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tests.paths import NODE_HELP, PLAYER_SCRIPT, THREE_PACKAGE

ROTATION_DEG = {"LINEAR": 1e-4, "STEP": 1e-4, "CUBICSPLINE": 1e-3}
"""Largest angle between three.js's and quatconv's rotation at any sampled time, by interpolation, for
float32 rotations. LINEAR and STEP are exact in both up to float32 rounding of keys and results (measured
worst about 1.3e-5 degrees); CUBICSPLINE is the same Hermite formula in float32 buffers (measured 1e-14)."""
INTEGER_ROTATION_DEG = {5122: 2e-3, 5123: 2e-3, 5120: 0.2, 5121: 0.2}
"""The same for normalized integer rotations (SHORT, BYTE). three.js slerps the decoded keys as they are,
not renormalized; a SHORT key is 1 +- 3e-5 long, a BYTE key up to 1 +- 0.0077, and slerp of keys that
are not unit turns the result away from the slerp of the unit keys, more the larger the step: measured up
to 1.2e-4 degrees for SHORT and 0.03 for BYTE on smooth tracks, 0.16 for BYTE between random rotations
(steps near 180 degrees; tests/cli/test_reduce.py). quatconv samples the normalized keys, as the glTF
spec intends. The bounds leave room above those."""
VECTOR_RTOL = 1e-5
"""Translations, scales and weights: relative to max(1, |value|) (three's results are float32)."""
MAX_KEY_TIMES = 300


class ThreePlayer:
    """One long-running `node tests/consumers/play.js`: path + times in, three.js's sampled values out."""

    def __init__(self) -> None:
        node = shutil.which("node")
        if node is None or not THREE_PACKAGE.exists():
            missing = "no node on PATH" if node is None else f"no {THREE_PACKAGE}"
            raise RuntimeError(
                f"three.js is not installed ({missing}): {NODE_HELP.format(folder='tests/consumers')}"
            )
        self._proc = subprocess.Popen(
            [node, str(PLAYER_SCRIPT)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, bufsize=1
        )
        self._lock = threading.Lock()
        self.played = 0

    def play(self, path: Path, times: dict[int, list[float]]) -> dict:
        request = json.dumps({"path": str(path), "times": {str(k): v for k, v in times.items()}})
        with self._lock:
            assert self._proc.stdin is not None and self._proc.stdout is not None
            self._proc.stdin.write(request + "\n")
            self._proc.stdin.flush()
            line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError("the three.js player ended unexpectedly")
        reply = json.loads(line)
        if "error" in reply:
            raise AssertionError(f"three.js could not load {path}: {reply['error']}")
        self.played += 1
        return reply

    def close(self) -> None:
        assert self._proc.stdin is not None and self._proc.stdout is not None
        self._proc.stdin.close()
        self._proc.wait(timeout=10)
        self._proc.stdout.close()


def sample_times(key_times: np.ndarray) -> np.ndarray:
    """Keys (at most MAX_KEY_TIMES of them, evenly picked), points between them, and both outsides."""
    keys = np.unique(key_times)
    if keys.size > MAX_KEY_TIMES:
        keys = keys[np.linspace(0, keys.size - 1, MAX_KEY_TIMES).round().astype(int)]
    between = [keys[:-1] + (keys[1:] - keys[:-1]) * f for f in (0.5, 1 / 3)] if keys.size > 1 else []
    outside = [max(0.0, keys[0] - 0.25), keys[0] - 0.25, keys[-1] + 0.25]
    return np.unique(np.concatenate([keys, *between, outside]))


def _reachable_nodes(doc: dict) -> set[int]:
    nodes = doc.get("nodes", [])
    seen: set[int] = set()
    stack = [n for scene in doc.get("scenes", []) for n in scene.get("nodes", [])]
    while stack:
        n = stack.pop()
        if n in seen or not 0 <= n < len(nodes):
            continue
        seen.add(n)
        stack.extend(nodes[n].get("children", []))
    return seen


def _output_component_types(doc: dict) -> dict[tuple[int, int, str], int]:
    """(animation, node, path) -> componentType of the channel's output accessor."""
    found = {}
    accessors = doc.get("accessors", [])
    for a, animation in enumerate(doc.get("animations", [])):
        for channel in animation.get("channels", []):
            target = channel.get("target", {})
            sampler = animation["samplers"][channel["sampler"]]
            if "node" in target:
                found[(a, target["node"], target["path"])] = accessors[sampler["output"]]["componentType"]
    return found


def written_by_quatconv(path: Path) -> bool:
    """Whether asset.generator names quatconv: the hook plays quatconv's outputs, not test inputs."""
    data = path.read_bytes()
    try:
        if data[:4] == b"glTF":
            length = int.from_bytes(data[12:16], "little")
            doc = json.loads(data[20 : 20 + length])
        else:
            doc = json.loads(data)
    except (ValueError, UnicodeDecodeError):
        return False
    generator = doc.get("asset", {}).get("generator", "") if isinstance(doc, dict) else ""
    return isinstance(generator, str) and generator.startswith("quatconv")


def rotation_angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between the rotations of two (N, 4) quaternion arrays, unit or not, in degrees."""
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    b = b * np.where(np.einsum("ij,ij->i", a, b) < 0, -1.0, 1.0)[:, None]
    return np.degrees(2 * np.arctan2(np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1)))


@dataclass
class Comparison:
    """The worst differences found, per (path, interpolation)."""

    worst: dict[tuple[str, str], float] = field(default_factory=dict)
    tracks: int = 0
    samples: int = 0

    def note(self, path: str, interpolation: str, value: float) -> None:
        key = (path, interpolation)
        self.worst[key] = max(self.worst.get(key, 0.0), value)


def compare_with_three(player: ThreePlayer, path: Path, *, against: Path | None = None) -> Comparison:
    """Play path in three.js and check it against quatconv's sampling of `against` (default: path itself).

    Fails (AssertionError) on any track three.js plays that quatconv does not, or the other way round, and
    on any difference over ROTATION_DEG / VECTOR_RTOL.
    """
    from quatconv.core.interpolate import sample
    from quatconv.io.gltf.reader import read_gltf_document

    doc, animations = read_gltf_document(against or path)
    stored = _output_component_types(doc.json)
    reachable = _reachable_nodes(doc.json)
    grids = {
        a.index: sample_times(np.concatenate([t.times for t in a.clip.tracks]))
        for a in animations
        if a.clip.tracks
    }
    reply = player.play(path, {k: v.tolist() for k, v in grids.items()})
    played = {entry["index"]: entry for entry in reply["animations"]}
    result = Comparison()
    for animation in animations:
        if not animation.clip.tracks:
            continue
        times = grids[animation.index]
        ours = {(t.target, t.path): t for t in animation.clip.tracks if t.target in reachable}
        theirs = {
            (t["node"], t["path"]): np.asarray(t["values"], dtype=np.float64)
            for t in played[animation.index]["tracks"]
        }
        assert set(theirs) == set(ours), (
            f"{path}: animation {animation.index}: three.js plays {sorted(theirs)}, quatconv reads {sorted(ours)}"
        )
        for key, track in ours.items():
            expected = sample(track, times)
            got = theirs[key]
            where = f"{path}: animation {animation.index} node {key[0]} {key[1]} ({track.interpolation})"
            assert got.shape == expected.shape, (
                f"{where}: three.js gave shape {got.shape}, quatconv {expected.shape}"
            )
            if track.path == "rotation":
                errors = rotation_angles_deg(got, expected)
                component = stored.get((animation.index, key[0], "rotation"), 5126)
                bound = INTEGER_ROTATION_DEG.get(component, ROTATION_DEG[track.interpolation])
                worst = int(np.argmax(errors))
                assert errors[worst] < bound, (
                    f"{where}: at t={times[worst]!r} three.js {got[worst].tolist()} is {errors[worst]:.3g} deg from "
                    f"quatconv's {expected[worst].tolist()} (bound {bound:g})"
                )
                result.note(track.path, track.interpolation, float(errors[worst]))
            else:
                scale = np.maximum(1.0, np.abs(expected))
                errors = (np.abs(got - expected) / scale).max(axis=-1)
                worst = int(np.argmax(errors))
                assert errors[worst] < VECTOR_RTOL, (
                    f"{where}: at t={times[worst]!r} three.js {got[worst].tolist()} differs from quatconv's "
                    f"{expected[worst].tolist()} by {errors[worst]:.3g} (relative)"
                )
                result.note(track.path, track.interpolation, float(errors[worst]))
            result.tracks += 1
            result.samples += times.size
    return result
