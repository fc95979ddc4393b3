"""`quatconv plot`: a PNG or SVG of each node's rotation over time, optionally against a second file.

Registered on the group by cli.py's last import; matplotlib (the extra quatconv[plot]) and numpy are
imported only when the command runs.
"""

from __future__ import annotations

import math
import os
from typing import Any

import click

from quatconv.cli.inspect import csv_options, reading_options
from quatconv.cli.main import cli
from quatconv.defaults import FIGURE_POSES
from quatconv.errors import listed, quoted

MAX_NODES = 12
"""Rows drawn without --only: a skeleton's 60 bones would make an unreadable picture."""
MAX_POSES = 24
"""--at's times at most: four rows of six panels."""


def _check_image(ctx: click.Context, param: click.Parameter, value: str) -> str:
    if os.path.splitext(value)[1].lower() not in (".png", ".svg"):
        raise click.BadParameter(f"{value!r}: the output must end in .png or .svg")
    return value


def _parse_nodes(ctx: click.Context, param: click.Parameter, value: str | None) -> list[str]:
    names = [n.strip() for n in (value or "").split(",") if n.strip()]
    if value is not None and not names:
        raise click.BadParameter("expected node names separated by commas")
    return names


def _parse_times(ctx: click.Context, param: click.Parameter, value: str | None) -> list[float] | None:
    if value is None:
        return None
    try:
        times = [float(t) + 0.0 for t in value.split(",") if t.strip()]  # + 0.0: "-0" is 0 s, not "-0 s"
    except ValueError:
        times = []
    if "_" in value:  # "1_0" is no time (float() reads 10), as it is no number in a CSV or BVH file
        times = []
    if not times or not all(math.isfinite(t) for t in times):
        raise click.BadParameter(f"{value!r}: expected times in seconds separated by commas (0.5,1,1.5)")
    if len(times) > MAX_POSES:
        raise click.BadParameter(f"{value!r}: {len(times)} times; at most {MAX_POSES} poses fit one picture")
    return times


@cli.command("plot")
@click.argument("input", type=click.Path(exists=True, dir_okay=False, allow_dash=True))
@click.option(
    "-o", "--output", required=True, metavar="OUT.png|OUT.svg", callback=_check_image, help="Image to write."
)
@click.option(
    "--compare",
    metavar="OTHER",
    type=click.Path(exists=True, dir_okay=False),
    help="Overlay this file's rotations (same node names) and plot the angle between the two.",
)
@click.option(
    "--animation",
    metavar="NAME",
    help="glTF input: plot this animation (also in OTHER) [default: the first].",
)
@click.option(
    "--only",
    metavar="NODE,...",
    callback=_parse_nodes,
    help=f"Plot only these nodes [default: every rotated node, at most {MAX_NODES}].",
)
@click.option(
    "--figure",
    is_flag=True,
    help="Draw the figure instead: the joints and bones of a BVH or glTF skeleton, posed at a few times.",
)
@click.option(
    "--at",
    metavar="SECONDS,...",
    callback=_parse_times,
    help=f"--figure: the times to pose it at [default: {FIGURE_POSES} from the first key to the last].",
)
@click.option(
    "--view",
    type=click.Choice(["auto", "xy", "zy", "xz"], case_sensitive=False),
    default="auto",
    show_default=True,
    help="--figure: the axes to the right and up (xz: from above); auto: xy or zy, whichever the joints "
    "spread along most.",
)
def plot_command(
    input: str,
    output: str,
    compare: str | None,
    animation: str | None,
    only: list[str],
    figure: bool,
    at: list[float] | None,
    view: str,
    **settings: Any,
) -> None:
    """Plot each node's quaternion components and angular speed over time, keys marked; or, with
    --figure, the skeleton itself.

    Rotations are drawn as quatconv reads and a glTF player plays them (CSV Euler, axis-angle and rotvec
    turns over 90 degrees get keys added, as convert does). With --compare the second file is drawn
    dashed, and a third column shows the angle between the two over time, sampled at the keys of both and
    on an even grid. --figure draws a BVH's joints, or a glTF's animated node hierarchy, as a stick
    figure in metres, one panel per time. Needs matplotlib: pip install 'quatconv[plot]'.

    \b
    Examples:
      quatconv plot door.glb -o door.png
      quatconv plot fixtures/door_euler.csv -o door.svg --euler XYZ --degrees
      quatconv plot fixtures/arm_quat.csv --compare arm.glb -o arm.png --only elbow
      quatconv plot fixtures/wave.bvh --figure -o wave.png --at 0.5,1,1.5
    """
    from quatconv.convert.inspection import read_keyframes
    from quatconv.convert.plotting import plot_rotations, require_matplotlib, rotation_tracks
    from quatconv.io.atomic import check_target, write_files_atomically
    from quatconv.io.gltf.writer import format_size
    from quatconv.options import MotionOptions

    require_matplotlib()  # before reading anything: say at once what is missing
    # The path rule (docs/reliability.md): a GLB named walk.png, given with -o walk.png, is not drawn over.
    reads = [(input, "the input"), (compare, "the file --compare reads")]
    check_target(output, [(path, what) for path, what in reads if path is not None and path != "-"])
    options = csv_options(settings)
    if figure or at is not None or view.lower() != "auto":
        _plot_figure(input, output, animation, at, None if view.lower() == "auto" else view.lower(),
                     figure=figure, compare=compare, only=only, length_unit=options.get("length_unit"))  # fmt: skip
        return
    data = read_keyframes(input, options, motion=MotionOptions())
    clip, name = _pick(data, animation)
    referenced = [(path, f"a file {name} references") for path in data.references]
    tracks = rotation_tracks(clip, only)
    if not only and len(tracks) > MAX_NODES:
        click.echo(
            f"Note: {name}: plotting the first {MAX_NODES} of {len(tracks)} rotated nodes; choose with --only",
            err=True,
        )
        tracks = tracks[:MAX_NODES]
    others = []
    labels = (name, "")
    if compare:
        other = read_keyframes(compare, options, motion=MotionOptions())
        other_clip, other_name = _pick(other, animation)
        referenced += [(path, f"a file {other_name} references") for path in other.references]
        others = [t for t in other_clip.tracks if t.path == "rotation"]
        labels = (name, other_name)
        unmatched = sorted({t.node for t in tracks} - {t.node for t in others})
        if len(unmatched) == len(tracks):
            click.echo(
                f"Note: {other_name}: no rotation channel on the same nodes; nothing to compare", err=True
            )
    title = f"{name} vs {labels[1]}" if compare else name
    image_format = os.path.splitext(output)[1].lower()[1:]
    result = plot_rotations(tracks, title=title, image_format=image_format, others=others, labels=labels)
    check_target(output, referenced)  # a model's texture is no place for its plot
    ((_, size),) = write_files_atomically([(output, [result.data])])
    compared = ""
    if result.worst_error is not None:
        node, time, degrees = result.worst_error
        compared = f"; largest angle between them {degrees:.3g} deg (node {quoted(node)} at {time:.4g} s)"
    click.echo(
        f"quatconv: {name}: plotted {len(result.nodes)} node(s){compared}; wrote {output} "
        f"({image_format.upper()}, {format_size(size)})",
        err=True,
    )


def _plot_figure(
    input: str,
    output: str,
    animation: str | None,
    at: list[float] | None,
    view: str | None,
    *,
    figure: bool,
    compare: str | None,
    only: list[str],
    length_unit: str | None,
) -> None:
    """plot --figure: read the skeleton, pose it, draw it, write the image, say what was drawn."""
    from quatconv.convert.figure_drawing import VIEWS, draw_figure
    from quatconv.convert.posing import bvh_figure, gltf_figure
    from quatconv.convert.sources import input_kind
    from quatconv.errors import UsageError
    from quatconv.io.atomic import check_target, write_files_atomically
    from quatconv.io.gltf.writer import format_size
    from quatconv.io.source import open_once

    if not figure:
        given = "--at" if at is not None else "--view"
        raise UsageError(f"{given} poses the figure: it applies with --figure", param="figure")
    for flag, value in (("--compare", compare), ("--only", only)):
        if value:
            raise UsageError(f"{flag} plots rotations; it does not apply with --figure", param="figure")
    name, source, head = open_once(input, None)
    kind = input_kind(name, head)
    if kind == "csv":
        raise UsageError(
            f"--figure: {name}: a CSV file holds flat nodes, no skeleton; --figure draws a BVH or glTF file's "
            "joints (convert the CSV with --model rig.glb, then plot that)",
            param="figure",
        )
    if kind == "bvh":
        if animation is not None:
            raise UsageError("--animation picks a glTF animation; a BVH file has one", param="animation")
        posed = bvh_figure(name, source, length_unit, at)
    else:
        posed = gltf_figure(name, source, animation, at)
    if animation is None and posed.animations > 1:
        click.echo(
            f"Note: {name}: posing animation {quoted(posed.animation)}, the first of {posed.animations}; "
            "choose with --animation",
            err=True,
        )
    image_format = os.path.splitext(output)[1].lower()[1:]
    drawn = draw_figure(posed, title=f"{name}: {posed.animation}", view=view, image_format=image_format)
    check_target(output, [(path, f"a file {name} references") for path in posed.references])
    ((_, size),) = write_files_atomically([(output, [drawn.data])])
    first, last = float(posed.times.min()), float(posed.times.max())  # --at's times come in any order
    when = (
        f"at {first:.4g} s"
        if posed.times.size == 1
        else f"at {posed.times.size} times from {first:.4g} to {last:.4g} s"
    )
    click.echo(
        f"quatconv: {name}: drew the figure ({len(posed.points)} joints and End Sites, "
        f"{len(posed.bones)} bone{'' if len(posed.bones) == 1 else 's'}) "
        f"{when}, {VIEWS[drawn.view].words} (--view {drawn.view}); wrote {output} "
        f"({image_format.upper()}, {format_size(size)})",
        err=True,
    )


def _pick(data: Any, animation: str | None) -> tuple[Any, str]:
    """The clip to plot: the named animation, or the first; and how to name the file in messages."""
    from quatconv.errors import InputDataError, UsageError

    if not data.clips:
        raise InputDataError(f"{data.name}: the file has no animations to plot")
    if animation is None:
        if len(data.clips) > 1:
            click.echo(
                f"Note: {data.name}: plotting animation {quoted(data.clips[0].name)}, the first of "
                f"{len(data.clips)}; choose with --animation",
                err=True,
            )
        return data.clips[0], data.name
    if data.format == "csv":
        return data.clips[0], data.name
    for clip in data.clips:
        if clip.name == animation:
            return clip, data.name
    names = listed(c.name for c in data.clips)
    raise UsageError(f"{data.name}: no animation named {quoted(animation)}; the file has {names}")


plot_command.params.extend(reading_options())
