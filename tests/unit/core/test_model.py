"""quatconv.core.model: Track and Clip are checked when built and refuse bad data with InputDataError."""

from __future__ import annotations

import dataclasses
import doctest

import numpy as np
import pytest

import quatconv.core.model as model
from quatconv.core.model import Clip, Track
from quatconv.errors import InputDataError, QuatconvError

IDENTITY = [0.0, 0.0, 0.0, 1.0]


def rotation_track(**changes):
    fields = {
        "node": "door",
        "path": "rotation",
        "times": [0.0, 1.0, 2.0],
        "values": [IDENTITY, [0, 0, 0.6, 0.8], [0, 0, 1.0, 0]],
        "interpolation": "LINEAR",
    }
    fields.update(changes)
    return Track(**fields)


def cubic_values(n, width=4):
    v = np.zeros((n, 3, width))
    v[:, 1, -1] = 1.0
    return v


# --- Valid tracks ---------------------------------------------------------------------------------------


def test_track_accepts_valid_data_and_reports_its_size():
    t = rotation_track()
    assert t.key_count == 3
    assert t.duration == 2.0
    assert t.times.dtype == np.float64 and t.values.dtype == np.float64
    np.testing.assert_array_equal(t.key_values, t.values)
    assert t.interpolation == "LINEAR"


@pytest.mark.parametrize(
    "path,values",
    [
        ("translation", [[0, 0, 0], [1, 2, 3]]),
        ("scale", [[1, 1, 1], [2, 2, 2]]),
        ("weights", [[0.0], [1.0]]),
        ("weights", [[0.0, 0.5, 1.0], [1.0, 0.5, 0.0]]),
        ("rotation", [IDENTITY, [0, 1, 0, 0]]),
    ],
)
@pytest.mark.parametrize("interpolation", ["LINEAR", "STEP"])
def test_track_accepts_each_path(path, values, interpolation):
    t = Track("n", path, [0.0, 0.5], values, interpolation)
    assert t.values.shape == np.asarray(values).shape


def test_cubicspline_track_holds_tangents_and_exposes_key_values():
    values = cubic_values(3)
    values[:, 0] = 5.0  # tangents need not be unit
    values[:, 2] = -7.0
    t = rotation_track(values=values, interpolation="CUBICSPLINE")
    assert t.values.shape == (3, 3, 4)
    np.testing.assert_array_equal(t.key_values, np.tile(IDENTITY, (3, 1)))


def test_rotation_keys_within_the_unit_tolerance_are_accepted():
    off = 1.0 + 0.5 * model.UNIT_TOLERANCE
    t = rotation_track(values=[IDENTITY, [0, 0, 0, off], IDENTITY])
    assert t.values[1, 3] == off


def test_track_arrays_are_read_only():
    t = rotation_track()
    assert not t.times.flags.writeable
    assert not t.values.flags.writeable
    with pytest.raises(ValueError):
        t.times[0] = -1.0
    with pytest.raises(ValueError):
        t.values[0, 3] = 2.0
    times = np.array([0.0, 1.0])
    t = Track("n", "translation", times, np.zeros((2, 3)))
    assert not t.times.flags.writeable
    assert times.flags.writeable  # the caller's own array is left writable


def test_track_is_frozen():
    t = rotation_track()
    with pytest.raises(dataclasses.FrozenInstanceError):
        t.path = "scale"


# --- Invalid tracks -------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "times,match",
    [
        ([0.0, 1.0, 1.0], r"times must strictly increase, key 2 .* follows key 1"),
        ([0.0, 2.0, 1.0], r"times must strictly increase, key 2 .* follows key 1"),
        ([1.0, 0.0, 2.0], r"times must strictly increase, key 1 .* follows key 0"),
    ],
)
def test_track_refuses_times_that_do_not_increase(times, match):
    with pytest.raises(InputDataError, match=match):
        rotation_track(times=times)


def test_non_increasing_times_message_shows_plain_numbers():
    """A user reads "key 2 (1.0) follows key 1 (1.0)", not numpy 2's "np.float64(1.0)" reprs (a fixed bug)."""
    with pytest.raises(InputDataError) as info:
        rotation_track(times=[0.0, 1.0, 1.0])
    message = str(info.value)
    assert "np.float64" not in message, message
    assert "key 2 (1.0) follows key 1 (1.0)" in message


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_track_refuses_non_finite_times(bad):
    with pytest.raises(InputDataError, match="times must be finite"):
        rotation_track(times=[0.0, bad, 2.0])


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_track_refuses_non_finite_values(bad):
    with pytest.raises(InputDataError, match="values must be finite"):
        Track("n", "translation", [0.0, 1.0], [[0, 0, 0], [0, bad, 0]])


@pytest.mark.parametrize(
    "times,match",
    [
        ([], r"non-empty 1-D array, got shape \(0,\)"),
        ([[0.0, 1.0, 2.0]], r"got shape \(1, 3\)"),
        (0.0, r"got shape \(\)"),
    ],
)
def test_track_refuses_times_of_the_wrong_shape(times, match):
    with pytest.raises(InputDataError, match=match):
        rotation_track(times=times)


@pytest.mark.parametrize(
    "path,values,expected",
    [
        ("rotation", np.zeros((3, 3)), r"values must have shape \(3, 4\), got \(3, 3\)"),
        ("rotation", np.tile(IDENTITY, (2, 1)), r"values must have shape \(3, 4\), got \(2, 4\)"),
        ("rotation", np.array(IDENTITY), r"got \(4,\)"),
        ("translation", np.zeros((3, 4)), r"values must have shape \(3, 3\), got \(3, 4\)"),
        ("scale", np.zeros((3, 2)), r"values must have shape \(3, 3\)"),
        ("weights", np.zeros(3), r"values must have shape \(3, W\), got \(3,\)"),
        ("translation", np.zeros((3, 3, 3)), r"got \(3, 3, 3\)"),
    ],
)
def test_track_refuses_values_of_the_wrong_shape(path, values, expected):
    with pytest.raises(InputDataError, match=expected):
        Track("n", path, [0.0, 1.0, 2.0], values)


@pytest.mark.parametrize(
    "values,expected",
    [
        (np.tile(IDENTITY, (3, 1)), r"values must have shape \(3, 3, 4\), got \(3, 4\)"),
        (np.zeros((3, 2, 4)), r"values must have shape \(3, 3, 4\), got \(3, 2, 4\)"),
        (np.zeros((2, 3, 4)), r"values must have shape \(3, 3, 4\), got \(2, 3, 4\)"),
        (np.zeros((3, 3, 3)), r"values must have shape \(3, 3, 4\), got \(3, 3, 3\)"),
    ],
)
def test_cubicspline_track_refuses_values_of_the_wrong_shape(values, expected):
    with pytest.raises(InputDataError, match=expected):
        rotation_track(values=values, interpolation="CUBICSPLINE")


def test_cubicspline_track_with_one_element_per_key_is_refused_as_input_data():
    """CUBICSPLINE values of shape (N, 1, 4) get the shape message (the value elements used to be taken
    before the shape was checked, raising IndexError)."""
    with pytest.raises(InputDataError, match=r"values must have shape \(3, 3, 4\), got \(3, 1, 4\)"):
        rotation_track(values=np.zeros((3, 1, 4)), interpolation="CUBICSPLINE")


@pytest.mark.parametrize(
    "length", [0.0, 0.5, 1.1, 1.0 + 2 * model.UNIT_TOLERANCE, 1.0 - 2 * model.UNIT_TOLERANCE]
)
def test_track_refuses_non_unit_quaternions(length):
    with pytest.raises(InputDataError, match=r"key 1 is not a unit quaternion \(length"):
        rotation_track(values=[IDENTITY, [0, 0, 0, length], IDENTITY])


def test_cubicspline_track_refuses_a_non_unit_value_element():
    values = cubic_values(3)
    values[2, 1] = [0, 0, 0, 0.9]
    with pytest.raises(InputDataError, match=r"key 2 is not a unit quaternion \(length 0.9\)"):
        rotation_track(values=values, interpolation="CUBICSPLINE")


@pytest.mark.parametrize("path", ["rotations", "Rotation", "position", ""])
def test_track_refuses_an_unknown_path(path):
    with pytest.raises(InputDataError, match="path must be one of translation, rotation, scale, weights"):
        Track("n", path, [0.0], [IDENTITY])


@pytest.mark.parametrize("interpolation", ["linear", "SLERP", "CUBIC", ""])
def test_track_refuses_an_unknown_interpolation(interpolation):
    with pytest.raises(
        InputDataError, match=f"interpolation must be one of LINEAR, STEP, CUBICSPLINE, got '{interpolation}'"
    ):
        rotation_track(interpolation=interpolation)


def test_cubicspline_track_needs_two_keys():
    with pytest.raises(InputDataError, match="CUBICSPLINE needs at least 2 keys, got 1"):
        rotation_track(times=[0.0], values=cubic_values(1), interpolation="CUBICSPLINE")


def test_track_errors_name_the_track_and_are_quatconv_errors():
    with pytest.raises(InputDataError) as info:
        Track("left arm", "scale", [0.0, 1.0], [[1, 1, 1]])
    assert str(info.value).startswith("track 'left arm' scale: ")
    assert isinstance(info.value, QuatconvError) and isinstance(info.value, ValueError)
    assert info.value.exit_code == 3


def test_single_key_tracks_are_allowed_for_linear_and_step():
    assert Track("n", "rotation", [0.0], [IDENTITY]).duration == 0.0
    assert Track("n", "translation", [3.0], [[1, 2, 3]], "STEP").key_count == 1


# --- Clip -----------------------------------------------------------------------------------------------


def test_clip_refuses_two_tracks_for_the_same_node_and_path():
    first = rotation_track()
    second = rotation_track(times=[0.0, 5.0, 6.0])
    with pytest.raises(InputDataError, match="clip 'walk': node 'door' has two rotation tracks"):
        Clip("walk", [first, Track("door", "translation", [0.0], [[0, 0, 0]]), second])


def test_clip_accepts_one_node_with_several_paths_and_one_path_on_several_nodes():
    tracks = [
        rotation_track(),
        Track("door", "translation", [0.5, 4.0], [[0, 0, 0], [1, 0, 0]]),
        rotation_track(node="lid", times=[-1.0, 0.0, 1.0]),
    ]
    clip = Clip("open", tracks)
    assert clip.nodes == ["door", "lid"]
    assert clip.key_count == 8
    assert clip.start == -1.0 and clip.end == 4.0
    assert clip.tracks == tracks and clip.tracks is not tracks


def test_clip_refuses_something_that_is_not_a_track():
    with pytest.raises(TypeError, match="expected Track objects, got dict"):
        Clip("walk", [{"node": "door"}])


# --- Docstring examples ---------------------------------------------------------------------------------


def test_model_docstring_examples_pass():
    result = doctest.testmod(model, verbose=False)
    assert result.attempted > 0
    assert result.failed == 0, f"{result.failed} of {result.attempted} docstring examples fail (see stdout)"
