"""`quatconv convert` around pipeline.convert: one input or many, --check, --error-on, --depfile, -j.

Batch runs go to worker processes and come back as JobResult (exit code, the stderr lines, the JSON
record), which the CLI prints in input order, so a log reads the same whatever -j is and whichever file
finished first. A worker never prints: its messages travel with its result.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any

from quatconv.cli import render
from quatconv.cli.messages import for_cli
from quatconv.errors import CheckError, QuatconvError, UsageError, WarningAsError, printable
from quatconv.system import usable_cpus

WARNING_CODES = (
    "W-AMBIGUOUS-STEP", "W-AMBIGUOUS-WRAP", "W-BVH-CHANNELS-LEFT-OUT", "W-BVH-NODES-RENAMED", "W-BVH-REST-TURN",
    "W-CSV-CHANNELS-LEFT-OUT", "W-CSV-INTERPOLATION",
    "W-CSV-NODES-RENAMED", "W-DENSE-KEYS", "W-EULER-MISMATCH", "W-FORMAT-OVERRIDDEN", "W-FULL-TURN-STEP",
    "W-LONG-CLIP", "W-OPTION-IGNORED", "W-RADIANS-LOOK-LIKE-DEGREES", "W-RESAMPLING-ERROR", "W-SPIN",
    "I-CONSTANT-KEPT", "I-DUPLICATES-MERGED", "I-INVALID-ROWS", "I-NO-ANIMATIONS", "I-NO-FIGURE",
    "I-TIME-SHIFTED",
    "I-UNWRAPPED", "I-COLUMNS-IGNORED",
)  # fmt: skip
"""Every code on_warning can get (tests check the sources name no other): W- warnings, I- notes."""
ALL_WARNINGS = "all-warnings"
"""--error-on all-warnings: every W- code (notes say what quatconv did on purpose, so they stay notes)."""


def parse_error_on(value: str | None) -> frozenset[str]:
    """--error-on CODE,...: known codes only, so a typo cannot silently turn the check off.

    >>> sorted(parse_error_on("w-ambiguous-step, I-UNWRAPPED"))
    ['I-UNWRAPPED', 'W-AMBIGUOUS-STEP']
    """
    codes: set[str] = set()
    for item in (value or "").split(","):
        code = item.strip().upper()
        if not code:
            continue
        if code == ALL_WARNINGS.upper():
            codes.update(c for c in WARNING_CODES if c.startswith("W-"))
        elif code in WARNING_CODES:
            codes.add(code)
        else:
            raise ValueError(
                f"{item.strip()!r} is not a warning code; known: {ALL_WARNINGS}, {', '.join(WARNING_CODES)}"
            )
    return frozenset(codes)


@dataclass(frozen=True)
class Job:
    """One conversion of a batch: its input and the output it writes."""

    input: str
    output: str
    options: Any = None  # its own ConvertOptions (--config), else the run's


@dataclass(frozen=True)
class RunSettings:
    """What every job of one `convert` call shares (sent to the workers, so plain data)."""

    options: Any  # pipeline.ConvertOptions
    quiet: bool = False
    verbose: bool = False
    check: bool = False
    error_on: frozenset[str] = frozenset()


@dataclass
class JobResult:
    """A finished job: what the CLI prints and reports for it, in input order."""

    job: Job
    exit_code: int
    messages: list[str] = field(default_factory=list)
    record: dict[str, Any] = field(default_factory=dict)
    files_read: list[str] = field(default_factory=list)
    skipped: bool = False


def plan_jobs(
    inputs: Sequence[str],
    output: str | None,
    directory: str | None,
    to: str | None,
    in_place: bool = False,
    keep_tree: bool = False,
) -> list[Job]:
    """Each input's output: -o for one input, else DIR/<stem>.<--to, default glb> (with keep_tree
    DIR/<the input's folder below the inputs' common folder>/<stem>.<ext>); with in_place and neither,
    each input itself.

    Everything that would make one job overwrite another's output, or an input, is a usage error here,
    before any work.
    """
    if len(inputs) == 1 and directory is None:
        return [Job(inputs[0], output or "-")]
    if keep_tree and "-" not in inputs and directory is not None:
        folders = [os.path.dirname(os.path.abspath(path)) for path in inputs]
        base = os.path.commonpath(folders)
        directories = [os.path.normpath(os.path.join(directory, os.path.relpath(f, base))) for f in folders]
    else:
        directories = [directory or ""] * len(inputs)
    if output is not None:
        what = "several inputs" if len(inputs) > 1 else "-d"
        raise UsageError(f"-o {output}: -o names one output; with {what} each input goes to DIR/<stem>.<ext>")
    if directory is None and not in_place:
        raise UsageError(f"{len(inputs)} inputs: give -d DIR for their outputs (DIR/<stem>.<ext>)")
    if "-" in inputs:
        raise UsageError("-: stdin has no name to make an output name from; give it alone, with -o")
    if directory is None:
        jobs = [Job(path, path) for path in inputs]
    else:
        ext = (to or "glb").lower()
        jobs = [
            Job(path, os.path.join(folder, os.path.splitext(os.path.basename(path))[0] + "." + ext))
            for path, folder in zip(inputs, directories, strict=True)
        ]
    _refuse_shared_outputs(jobs, in_place)
    return jobs


def _same_file_key(path: str) -> str:
    # casefold: on macOS and Windows Walk.csv and walk.csv name the same file; realpath: a folder given
    # through a symlink, or `sub/..`, is the folder it leads to.
    return os.path.normcase(os.path.realpath(path)).casefold()


def _refuse_shared_outputs(jobs: Sequence[Job], in_place: bool) -> None:
    by_output: dict[str, str] = {}
    for job in jobs:
        key = _same_file_key(job.output)
        if key in by_output:
            raise UsageError(
                f"{job.input}: {by_output[key]} and {job.input} would both write {job.output}; rename one, "
                "keep their folders below -d with --keep-tree, or convert them in separate calls"
            )
        by_output[key] = job.input
    if in_place:
        return
    sources = {_same_file_key(job.input): job.input for job in jobs}
    for job in jobs:
        clash = sources.get(_same_file_key(job.output))
        if clash is not None:
            raise UsageError(
                f"{clash}: its output {job.output} would overwrite the input {clash} (--in-place allows it)"
            )


def run_job(job: Job, settings: RunSettings, emit: Callable[[str], None]) -> Any:
    """One conversion with --check and --error-on; messages go to emit. Returns the ConvertReport.

    Raises QuatconvError on failure; with --check, CheckError when the file on disk is missing or stale.
    """
    from quatconv.convert.flow import convert_file
    from quatconv.io.atomic import capture_writes

    def on_warning(code: str, message: str) -> None:
        if code in settings.error_on:
            # Raised where the warning happens: nothing after it runs, so nothing is written.
            raise WarningAsError(f"{message} [{code}, an error with --error-on]")
        if not settings.quiet:
            # I- codes are notes: what quatconv did on purpose. W- codes are warnings: check the input.
            emit(f"{'Note' if code.startswith('I-') else 'Warning'}: {message} [{code}]")

    def on_read(line: str) -> None:
        if not settings.quiet:
            emit(line)

    options = job.options if job.options is not None else settings.options
    started = time.perf_counter()
    if settings.check:
        with capture_writes() as produced:
            report = convert_file(job.input, job.output, options, on_warning, on_read)
        problems = [p for p in (_compare(path, data) for path, data in produced) if p]
        if problems:
            raise CheckError("; ".join(problems))
    else:
        report = convert_file(job.input, job.output, options, on_warning, on_read)
    if settings.quiet:
        if settings.options.dry_run:  # what a dry run prints is its result
            emit(render.summary(report))
        return report
    if report.reduction:
        emit(render.reduction_table(report, max_rows=sys.maxsize if settings.verbose else 20))
    if settings.check:
        paths = ", ".join(printable(path, limit=None) for path, _ in report.files)
        emit(f"quatconv: {report.input}: {paths} up to date")
    else:
        emit(render.summary(report))
    if settings.verbose:
        read = ", ".join(printable(path, limit=None) for path in dict.fromkeys(report.files_read))
        emit(f"quatconv: {report.input}: read {read or 'stdin'}")
        emit(f"quatconv: {report.input}: {time.perf_counter() - started:.3f} s")
    return report


def _compare(path: str, expected: bytes) -> str:
    """'' when the file holds exactly expected, else what is wrong, starting with the path."""
    try:
        with open(path, "rb") as handle:
            actual = handle.read()
    except FileNotFoundError:
        return f"{path}: missing"
    except OSError as exc:
        return f"{path}: cannot read: {exc.strerror or exc}"
    if actual == expected:
        return ""
    first = next(
        (i for i, (a, b) in enumerate(zip(actual, expected, strict=False)) if a != b),
        min(len(actual), len(expected)),
    )
    return (
        f"{path}: differs from what quatconv writes (first difference at byte {first}; "
        f"{len(actual)} bytes on disk, {len(expected)} written now)"
    )


def failure_record(job: Job, exc: QuatconvError) -> dict[str, Any]:
    """The JSON report of a failed job (docs/build-systems.md "Reports")."""
    output = None if job.output == "-" else job.output
    return {"input": job.input, "output": output, "error": for_cli(exc), "exit_code": exc.exit_code}


def success_record(report: Any, settings: RunSettings) -> dict[str, Any]:
    record = dict(report.to_json())
    if settings.check:
        record["check"] = "up to date"
    return record


def work(job: Job, settings: RunSettings) -> JobResult:
    """Run one job without printing: its messages, exit code and report come back in the JobResult."""
    messages: list[str] = []
    result = JobResult(job, 0, messages)
    try:
        report = run_job(job, settings, messages.append)
    except QuatconvError as exc:
        messages.append(f"Error: {for_cli(exc)}")
        result.exit_code, result.record = exc.exit_code, failure_record(job, exc)
    except Exception as exc:  # a bug: the traceback travels with the result, like the CLI prints it
        from quatconv import __version__

        messages += traceback.format_exc().rstrip("\n").split("\n")
        messages.append(f"Error: internal error (a bug in quatconv {__version__}, please report it): {exc!r}")
        result.exit_code = 1
        result.record = {"input": job.input, "output": job.output, "error": repr(exc), "exit_code": 1}
    else:
        result.record = success_record(report, settings)
        result.files_read = list(report.files_read)
    return result


def worker_count(jobs: int, files: int) -> int:
    """-j N: N processes (0 = the CPUs this process may use), never more than there are files."""
    if jobs == 0:
        jobs = usable_cpus()
    return max(1, min(jobs, files))


def worker_pool(workers: int) -> Executor:
    """The process pool of -j N (N > 1); its workers have the batch code loaded before the first job."""
    from quatconv.convert.many import process_pool

    return process_pool(workers, preload=["quatconv.cli.batch"])


def run_batch(
    jobs: Sequence[Job], settings: RunSettings, executor: Executor | None, fail_fast: bool
) -> Iterator[JobResult]:
    """Yield each job's result in input order: in this process, one after the other, when executor is
    None (-j 1), else as tasks of the executor (the -j process pool, a Dask cluster's executor).

    A task the executor loses (its worker was killed: convert.many.WorkerDied) is a failed job (exit 1)
    and stops no other: the -j pool runs the other tasks again in new workers. With fail_fast, the first failure (in input order) stops the rest: jobs not yet started
    are yielded as skipped. The caller owns the executor: it shuts it down, then calls
    io.atomic.remove_stale_temporaries.
    """
    from quatconv.convert.many import in_order

    yield from in_order(
        executor,
        lambda job: executor.submit(work, job, settings),  # type: ignore[union-attr]
        jobs,
        fail_fast=fail_fast,
        failed=lambda result: result.exit_code != 0,
        skipped=lambda job: JobResult(job, 0, skipped=True),
        lost=_lost,
        run_here=lambda job: work(job, settings),
    )


def _lost(job: Job, exc: BaseException) -> JobResult:
    from quatconv.convert.many import lost_message

    error = QuatconvError(lost_message(job.input, exc))
    return JobResult(job, error.exit_code, [f"Error: {error}"], failure_record(job, error))
