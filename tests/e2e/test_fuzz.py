"""Fuzzing: hypothesis mutates valid CSV, GLB and BVH inputs and runs the whole conversion in process.

Mutations: byte flips, truncation, inserted and deleted bytes; for CSV and BVH also deleted, repeated and
swapped lines and hostile cells (BVH: words, braces included); for GLB also JSON edits (a value deleted, swapped with another of the
document, or replaced by a hostile one: negative, huge, 2^32, NaN-like, wrong type), re-packed into a
well-formed container so the mutation reaches the reader behind it. The property: the conversion
succeeds and the Khronos validator accepts the output (with no issue the input did not have), or it
fails with a QuatconvError of exit code 3 or 4 and writes nothing. Anything else (another exception,
a numpy warning, which pytest turns into an error, a hang) is a bug: fix it in quatconv/ and add the
input to tests/corpus/make_corpus.py.

CI budget: a fixed number of examples per harness, derandomized so every run tries the same inputs
(about 60 s for both on this project's machine). `make fuzz` sets QUATCONV_FUZZ_EXAMPLES for more.
"""

from __future__ import annotations

import json
import os
import struct
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quatconv.convert.flow import convert_file as convert
from quatconv.errors import QuatconvError
from quatconv.options import ConvertOptions
from tests.gltf_builder import SHORT, GltfBuilder, glb_container
from tests.paths import FIXTURES, TESTS

EXAMPLES = int(os.environ.get("QUATCONV_FUZZ_EXAMPLES", "2000"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

CSV_SEEDS = [
    (b"time,qx,qy,qz,qw\n0,0,0,0,1\n0.5,0,0.3826834,0,0.9238795\n1,0,0.7071068,0,0.7071068\n", {}),
    (b"time,node,rx,ry,rz,tx,ty,tz\n0,a,0,0,0,0,0,0\n0,b,10,0,0,1,0,0\n1,a,0,90,0,0,1,0\n1,b,0,0,270,1,1,0\n", {"euler": "XYZ", "degrees": True}),
    (b"time;ax;ay;az;angle\n0;0;0;1;0\n1;0;0;1;90\n2;0;1;0;180\n", {"degrees": True}),
    (b"# sensor\ntime,rvx,rvy,rvz,sx,sy,sz\n0,0,0,0,1,1,1\n0.01,0.1,0,0,1,2,1\n", {}),
    ((FIXTURES / "tumble_matrix.csv").read_bytes()[:600].rsplit(b"\n", 1)[0] + b"\n", {}),
]  # fmt: skip
HOSTILE_CELLS = ["", "nan", "inf", "-inf", "1e400", "1e-400", "-0", "abc", "1,5", '"', "\x00", "\xe9", "9" * 400, "1e308", "0x10"]  # fmt: skip
HOSTILE_JSON = [-1, 0, 1, 3, 2**31 - 1, 2**32, 2**64, -(2**63), 1e308, -0.5, 0.5, "x", "", None, [], {}, True, [0], {"a": 1}]  # fmt: skip


def _bvh_seeds() -> list[bytes]:
    """The rule files, and the real mocapbank clip cut to its first 6 frames (a small, real hierarchy)."""
    rules = sorted((TESTS / "data" / "bvh" / "rules").glob("*.bvh"))
    real = (TESTS / "data" / "bvh" / "20tab_test_mocapbank.bvh").read_bytes().split(b"\r\n")
    motion = real.index(b"MOTION")
    clip = [*real[: motion + 1], b"Frames: 6", real[motion + 2], *real[motion + 3 : motion + 9], b""]
    return [path.read_bytes() for path in rules] + [b"\r\n".join(clip)]


BVH_SEEDS = _bvh_seeds()
HOSTILE_WORDS = [*HOSTILE_CELLS, "{", "}", "{ {", "} }", "ROOT X", "JOINT X", "End Site", "OFFSET 0 0 0", "CHANNELS 3 Xrotation Yrotation Zrotation",
                 "CHANNELS 99", "MOTION", "Frames: 99999999999999", "Frame Time: 0", "1e38", "-1e38", "Xposition", "Zrotation"]  # fmt: skip


def _glb_seeds() -> list[bytes]:
    b = GltfBuilder()
    node = b.add_node("door")
    times = b.add_times([0.0, 0.5, 1.0])
    keys = b.add_values([[0, 0, 0, 1], [0, 0, 0.38268343, 0.9238795], [0, 0, 0.70710677, 0.70710677]])
    b.add_animation([(node, "rotation", times, keys, "LINEAR")], name="open")
    linear = b.glb_bytes()

    b = GltfBuilder()
    node = b.add_node("arm", mesh=b.add_triangle_mesh(morph_targets=2))
    times = b.add_times([0.0, 1.0])
    short = b.add_values([[0, 0, 0, 1], [0, 0.70710677, 0, 0.70710677]], SHORT)
    weights = b.add_values([[0.0], [1.0], [1.0], [0.0]])
    moves = b.add_values([[0, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 0]])
    b.add_animation(
        [(node, "rotation", times, short, "STEP"), (node, "weights", times, weights, "LINEAR"),
         (node, "translation", times, moves, "CUBICSPLINE")],
        name="mixed",
    )  # fmt: skip
    index_view = b.add_view(np.array([1], "<u1").tobytes())
    value_view = b.add_view(np.array([0, 0, 0.38268343, 0.9238795], "<f4").tobytes())
    sparse = b.add_accessor(None, 5126, "VEC4", 2, sparse=b.sparse(1, index_view, 5121, value_view))
    b.json["animations"][0]["samplers"][0]["output"] = sparse
    b.json["animations"][0]["samplers"][0]["interpolation"] = "LINEAR"
    mixed = b.glb_bytes()
    return [linear, mixed]


GLB_SEEDS = _glb_seeds()


def _byte_mutations(draw, data: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(draw(st.integers(0, 3))):
        if not out:
            break
        op = draw(st.sampled_from(["flip", "truncate", "insert", "delete"]))
        at = draw(st.integers(0, len(out) - 1))
        if op == "flip":
            out[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "truncate":
            del out[at:]
        elif op == "insert":
            out[at:at] = draw(st.binary(min_size=1, max_size=8))
        else:
            del out[at : at + draw(st.integers(1, 16))]
    return bytes(out)


def _move_lines(draw, lines: list[bytes], op: str, i: int) -> bool:
    """The line mutations CSV and BVH share, on line i and a second line drawn here: delete (unless it
    is the last line), repeat, swap. False for another op (the caller's own), which draws no line."""
    if op not in ("delete", "repeat", "swap"):
        return False
    j = draw(st.integers(0, len(lines) - 1))
    if op == "delete" and len(lines) > 1:
        del lines[i]
    elif op == "repeat":
        lines.insert(i, lines[j])
    elif op == "swap":
        lines[i], lines[j] = lines[j], lines[i]
    return True


@st.composite
def mutated_csv(draw) -> tuple[bytes, dict]:
    data, options = draw(st.sampled_from(CSV_SEEDS))
    lines = data.split(b"\n")
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["delete", "repeat", "swap", "cell"]))
        i = draw(st.integers(0, len(lines) - 1))
        if _move_lines(draw, lines, op, i):
            continue
        separator = b";" if b";" in lines[i] else b","  # op "cell"
        cells = lines[i].split(separator)
        k = draw(st.integers(0, len(cells) - 1))
        cells[k] = draw(st.sampled_from(HOSTILE_CELLS)).encode("utf-8")
        lines[i] = separator.join(cells)
    return _byte_mutations(draw, b"\n".join(lines)), options


@st.composite
def mutated_bvh(draw) -> bytes:
    lines = draw(st.sampled_from(BVH_SEEDS)).splitlines()
    for _ in range(draw(st.integers(0, 3))):
        op = draw(st.sampled_from(["delete", "repeat", "swap", "word", "word"]))
        i = draw(st.integers(0, len(lines) - 1))
        if _move_lines(draw, lines, op, i):
            continue
        words = lines[i].split() or [b""]  # op "word"
        k = draw(st.integers(0, len(words) - 1))
        words[k] = draw(st.sampled_from(HOSTILE_WORDS)).encode("utf-8")
        lines[i] = b" ".join(words)
    return _byte_mutations(draw, b"\n".join(lines) + b"\n")


def _json_slots(value, slots: list) -> None:
    if isinstance(value, dict):
        for key, item in value.items():
            slots.append((value, key))
            _json_slots(item, slots)
    elif isinstance(value, list):
        for index, item in enumerate(value):
            slots.append((value, index))
            _json_slots(item, slots)


@st.composite
def mutated_glb(draw) -> bytes:
    data = draw(st.sampled_from(GLB_SEEDS))
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + length])
    bin_chunk = data[28 + length :]
    for _ in range(draw(st.integers(0, 3))):
        slots: list = []
        _json_slots(doc, slots)
        container, key = draw(st.sampled_from(slots))
        op = draw(st.sampled_from(["delete", "swap", "hostile", "hostile"]))
        if op == "delete":
            del container[key]
        elif op == "swap":
            other, other_key = draw(st.sampled_from(slots))
            container[key] = json.loads(json.dumps(other[other_key]))
        else:
            # A copy: later mutations may edit it in place, and HOSTILE_JSON's lists and objects are shared
            # by every example (editing them made hypothesis's generation inconsistent, at 20,000 examples).
            container[key] = json.loads(json.dumps(draw(st.sampled_from(HOSTILE_JSON))))
    text = json.dumps(doc).encode()
    binary = bytes(bin_chunk) if draw(st.booleans()) else _byte_mutations(draw, bytes(bin_chunk))
    packed = glb_container(text, binary or None)
    return packed if draw(st.integers(0, 4)) else _byte_mutations(draw, packed)


def _check(data: bytes, suffix: str, options: dict, validator) -> None:
    with tempfile.TemporaryDirectory() as folder:
        src = Path(folder) / f"in{suffix}"
        out = Path(folder) / "out.glb"
        src.write_bytes(data)
        try:
            convert(
                str(src), str(out), ConvertOptions.from_flat(**options), on_warning=lambda code, message: None
            )
        except QuatconvError as exc:
            assert exc.exit_code in (3, 4), f"exit code {exc.exit_code}: {exc}"
            assert str(exc).startswith(str(src)), f"the message does not start with the place: {exc}"
            assert not out.exists()
            return
        inherited = Counter()
        if suffix == ".glb":
            try:
                inherited = validator.issue_counts(src)
            except RuntimeError:
                pass  # an input the validator cannot parse at all: the output must then be clean
        validator.assert_valid(out, inherited)


@pytest.mark.no_validate  # the inputs are mutated on purpose; each output is validated in _check
@FUZZ
@given(case=mutated_csv())
def test_fuzz_csv(case, validator):
    data, options = case
    _check(data, ".csv", options, validator)


@pytest.mark.no_validate
@FUZZ
@given(data=mutated_glb())
def test_fuzz_glb(data, validator):
    _check(data, ".glb", {}, validator)


@pytest.mark.no_validate
@settings(
    FUZZ, max_examples=max(1, EXAMPLES // 2)
)  # a BVH example converts a whole skeleton: half the budget
@given(data=mutated_bvh())
def test_fuzz_bvh(data, validator):
    _check(data, ".bvh", {}, validator)
