"""cli.messages.for_cli: an error's parameters, named in API terms by the library, said as flags."""

from __future__ import annotations

import pickle

import pytest

from quatconv.cli.messages import flag, for_cli
from quatconv.errors import InputDataError, OutputError, QuatconvError, UsageError


@pytest.mark.parametrize(
    ("message", "params", "expected"),
    [
        ("sort them, or pass `sort=True`", ("sort",), "sort them, or pass --sort"),
        ("raise the limit with `max_keys=N`", ("max_keys",), "raise the limit with --max-keys N"),
        ("shift it (`time_offset='auto'`)", ("time_offset",), "shift it (--time-offset auto)"),
        ("turn insertion off with `max_step=0`)", ("max_step",), "turn insertion off with --max-step 0)"),
        ("lower `fps`, check `time_unit`", ("fps", "time_unit"), "lower --fps, check --time-unit"),
        ("or pass `duplicates='first'|'last'|'mean'`", ("duplicates",), "or pass --duplicates first|last|mean"),
        ("`relative_to='frame:3'`: node 'n'", ("relative_to",), "--relative-to frame:3: node 'n'"),
        ('`on_invalid="hold"`: no row', ("on_invalid",), "--on-invalid hold: no row"),
    ],
)  # fmt: skip
def test_for_cli_says_each_listed_parameter_as_its_flag(message, params, expected):
    assert for_cli(InputDataError(message, params=params)) == expected


def test_for_cli_rewrites_only_listed_names_between_backticks():
    # A file or node called like a parameter is not a parameter; an unlisted name stays as written.
    exc = InputDataError(
        "fps.csv: 30 fps in node 'fps' is too many; lower `fps` or `sort=True`", params=("fps",)
    )
    assert for_cli(exc) == "fps.csv: 30 fps in node 'fps' is too many; lower --fps or `sort=True`"


def test_for_cli_leaves_a_message_without_params_as_it_is():
    assert for_cli(UsageError("--check writes nothing for --verify to read back")) == (
        "--check writes nothing for --verify to read back"
    )
    assert for_cli(ValueError("pass `sort=True`")) == "pass `sort=True`"


def test_every_quatconv_error_carries_params():
    assert QuatconvError("x").params == () and InputDataError("x", params=["sort"]).params == ("sort",)
    usage = UsageError("x", param="time_unit", params=("frame_rate",))
    assert (usage.param, usage.params) == ("time_unit", ("frame_rate",))
    output = OutputError("cannot write", params=("output",))  # an OSError too
    assert isinstance(output, OSError) and str(output) == "cannot write" and output.params == ("output",)
    # Batch workers may pickle errors: the params travel with them.
    assert pickle.loads(pickle.dumps(InputDataError("x", params=("sort",)))).params == ("sort",)


def test_flag():
    assert [flag(n) for n in ("sort", "max_keys", "time_offset")] == ["--sort", "--max-keys", "--time-offset"]
