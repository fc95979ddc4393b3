"""What `quatconv convert` does once its options are parsed: one input, or a batch in input order.

One input runs in this process and prints as it goes, and a failure propagates to QuatconvGroup (its
exit code, the "Try --help" line for usage errors). A batch prints each file's messages when its turn
comes, then one summary line, and exits with the worst exit code.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
from collections.abc import Iterable, Iterator, Sequence
from concurrent.futures import Executor
from contextlib import contextmanager
from typing import Any

import click

from quatconv.cli.batch import (
    Job,
    JobResult,
    RunSettings,
    failure_record,
    plan_jobs,
    run_batch,
    run_job,
    success_record,
    worker_count,
    worker_pool,
)
from quatconv.cli.messages import for_terminal
from quatconv.errors import OutputError, QuatconvError, UsageError
from quatconv.io.atomic import remove_stale_temporaries
from quatconv.options import output_files


def run_convert(
    inputs: Sequence[str],
    output: str | None,
    directory: str | None,
    options: Any,
    quiet: bool,
    report_to: str | None,
    *,
    jobs: int,
    fail_fast: bool,
    check: bool,
    depfile: str | None,
    error_on: frozenset[str],
    verbose: bool,
    scheduler: str | None = None,
    keep_tree: bool = False,
    per_input: dict[str, Any] | None = None,
) -> None:
    """Run convert for the CLI; raises QuatconvError (one input) or exits with the worst code (a batch).

    A batch runs here (-j 1), in worker processes (-j N) or on a Dask cluster (scheduler, with -d); the
    workers of a cluster may run in another folder, so its paths are made absolute first.
    """
    if scheduler is not None and directory is not None:
        from quatconv.cli.cluster import refuse_unshared_inputs

        refuse_unshared_inputs(inputs)
        inputs = [path if path == "-" else os.path.abspath(path) for path in inputs]
        directory = os.path.abspath(directory)
    planned = plan_jobs(inputs, output, directory, options.to, options.in_place, keep_tree)
    if per_input is not None:  # --config: each input's own options
        planned = [dataclasses.replace(job, options=per_input[job.input]) for job in planned]
    _check_modes(planned, options, check, depfile)
    made = set()
    if directory is not None and not check and not options.dry_run:
        made = {directory} | {os.path.dirname(job.output) for job in planned}
    _check_side_files(planned, depfile, report_to, made)
    settings = RunSettings(options, quiet, verbose, check, error_on)
    if len(planned) == 1 and directory is None:
        _run_one(planned[0], settings, report_to, depfile)
        return
    if made:
        for folder in sorted(made):
            try:
                os.makedirs(folder, exist_ok=True)
            except OSError as exc:
                raise OutputError(
                    f"{folder}: cannot create the output folder: {exc.strerror or exc}"
                ) from None
    writes = directory is not None and not check and not options.dry_run
    try:
        with _executor(planned, scheduler, worker_count(jobs, len(planned)), writes) as executor:
            _run_many(planned, settings, report_to, depfile, executor, fail_fast)
    finally:
        if scheduler is not None or worker_count(jobs, len(planned)) > 1:
            remove_stale_temporaries(job.output for job in planned)


@contextmanager
def _executor(
    jobs: Sequence[Job], scheduler: str | None, workers: int, writes: bool
) -> Iterator[Executor | None]:
    """Where a batch runs: None (here, -j 1), the -j process pool, or a Dask cluster's executor."""
    if scheduler is not None:
        from quatconv.cli.cluster import cluster_executor

        folders = sorted({os.path.dirname(job.output) for job in jobs}) if writes else []
        with cluster_executor(scheduler, [job.input for job in jobs], folders) as executor:
            yield executor
    elif workers > 1:
        with worker_pool(workers) as pool:
            yield pool
    else:
        yield None


def _check_modes(jobs: Sequence[Job], options: Any, check: bool, depfile: str | None) -> None:
    to_stdout = any(job.output == "-" for job in jobs)
    if check and options.dry_run:
        raise UsageError("--check computes the output to compare it; --dry-run computes none")
    if check and options.reduction.verify:
        raise UsageError("--check writes nothing for --verify to read back")
    if check and to_stdout:
        raise UsageError("--check compares with the file at the output path; give -o FILE, not stdout")
    if depfile is not None:
        if options.dry_run:
            raise UsageError("--depfile lists what an output was made from; --dry-run makes none")
        if to_stdout or any(job.input == "-" for job in jobs):
            raise UsageError("--depfile names files; stdin and stdout are not files make can check")


def _run_files(jobs: Sequence[Job], files_read: Sequence[str] = ()) -> list[tuple[str, str]]:
    """What --depfile and --report must not be written over: the inputs, the files they reference, the
    outputs (a .gltf's .bin too)."""
    named = [(job.input, "an input") for job in jobs if job.input != "-"]
    named += [(path, "a file the conversion read") for path in files_read]
    named += [(path, "an output of this run") for job in jobs for path in output_files(job.output)]
    return named


def _check_side_files(
    jobs: Sequence[Job], depfile: str | None, report_to: str | None, made: Iterable[str] = ()
) -> None:
    """--depfile and --report name files of their own: refused before any conversion when one is an
    input, an output, the other, a device or a system file, or lies in a folder that does not exist
    and that the run does not make (made: the -d folders)."""
    from quatconv.io.atomic import check_target

    named = _run_files(jobs)
    making = {os.path.abspath(folder) for folder in made}
    for side in (depfile, None if report_to is None or report_to.lower() == "json" else report_to):
        folder = os.path.dirname(os.path.abspath(side)) if side is not None else ""
        if side is not None and not os.path.isdir(folder) and folder not in making:
            # Before any work: a batch's depfile and report are written at its end.
            raise OutputError(f"{side}: cannot write: the folder {folder} does not exist")
    if depfile is not None:
        check_target(depfile, named)
        # The paths the rules will name, as far as they are known now (referenced files come later).
        _depfile_text([(job.output, [job.input]) for job in jobs])
        named.append((depfile, "the --depfile"))
    if report_to is not None and report_to.lower() != "json":
        check_target(report_to, named)


def _dump(record: dict[str, Any]) -> str:
    return json.dumps(record, sort_keys=False, allow_nan=False) + "\n"


def _write_file(path: str, text: str, protected: Sequence[tuple[str, str]] = ()) -> None:
    from quatconv.io.atomic import refuse_overwriting, write_files_atomically

    with refuse_overwriting(lambda: protected):
        write_files_atomically([(path, [text.encode()])])


def _depfile_text(results: Sequence[tuple[str, Sequence[str]]]) -> str:
    from quatconv.io.depfile import dependency_rules

    try:
        return dependency_rules(results, base=os.getcwd())
    except ValueError as exc:
        raise UsageError(f"--depfile: {exc}") from None


def _run_one(job: Job, settings: RunSettings, report_to: str | None, depfile: str | None) -> None:
    """One conversion, all or nothing: its output (with .bin and images), depfile and report are renamed
    into place together after every one of them (and --verify) succeeded. A failure leaves none of them,
    except the report, which then records the failure."""
    from quatconv.io.atomic import all_or_nothing

    def emit(line: str) -> None:
        click.echo(for_terminal(line), err=True)

    to_stdout = report_to is not None and report_to.lower() == "json"
    try:
        with all_or_nothing():
            report = run_job(job, settings, emit)
            protected = _run_files([job], report.files_read)
            if depfile is not None and not settings.check:
                _write_file(depfile, _depfile_text([(job.output, report.files_read)]), protected)
            record = _dump(success_record(report, settings))
            if report_to is not None and not to_stdout:
                _write_file(report_to, record, protected)
    except QuatconvError as exc:
        if report_to is not None:
            _report(report_to, [_dump(failure_record(job, exc))], _run_files([job]))
        raise
    if to_stdout:
        click.echo(record, nl=False)


def _report(where: str, lines: Sequence[str], protected: Sequence[tuple[str, str]] = ()) -> None:
    """JSON Lines: to stdout for "json", else atomically to the file."""
    if where.lower() == "json":
        click.echo("".join(lines), nl=False)
    else:
        _write_file(where, "".join(lines), protected)


def _run_many(
    jobs: Sequence[Job],
    settings: RunSettings,
    report_to: str | None,
    depfile: str | None,
    executor: Executor | None,
    fail_fast: bool,
) -> None:
    to_stdout = report_to is not None and report_to.lower() == "json"
    records: list[str] = []
    results: list[JobResult] = []
    # A bar only for a person watching: never in pipes, CI logs or files.
    show_bar = len(jobs) > 1 and not settings.quiet and sys.stderr.isatty()
    stream = run_batch(jobs, settings, executor, fail_fast)
    if show_bar:
        with click.progressbar(length=len(jobs), label="quatconv", file=sys.stderr) as bar:
            for result in stream:
                click.echo("\r\x1b[K", nl=False, err=True)  # clear the bar's line before the messages
                _print_result(result, to_stdout, records)
                results.append(result)
                bar.update(1)
    else:
        for result in stream:
            _print_result(result, to_stdout, records)
            results.append(result)
    done = [r for r in results if not r.skipped and r.exit_code == 0]
    _write_batch_side_files(jobs, results, done, records if report_to and not to_stdout else None,
                            report_to, None if settings.check else depfile)  # fmt: skip
    worst = max((r.exit_code for r in results), default=0)
    failed = [r for r in results if r.exit_code]
    skipped = sum(r.skipped for r in results)
    if not settings.quiet or failed:
        verb = "up to date" if settings.check else "read" if settings.options.dry_run else "converted"
        summary = f"quatconv: {len(results)} files: {len(done)} {verb}, {len(failed)} failed"
        if skipped:
            summary += f", {skipped} skipped (--fail-fast)"
        click.echo(summary + (f" (exit {worst})" if worst else ""), err=True)
    if worst:
        sys.exit(worst)


def _write_batch_side_files(
    jobs: Sequence[Job],
    results: Sequence[JobResult],
    done: Sequence[JobResult],
    records: Sequence[str] | None,
    report_to: str | None,
    depfile: str | None,
) -> None:
    """A batch's report file and depfile, together; if either cannot be written, the outputs this batch
    wrote are removed too, so make never finds a fresh output without the depfile that lists its inputs."""
    from quatconv.io.atomic import all_or_nothing

    protected = _run_files(jobs, [path for r in results for path in r.files_read])
    try:
        with all_or_nothing():
            if records is not None and report_to is not None:
                _write_file(report_to, "".join(records), protected)
            if depfile is not None:
                _write_file(depfile, _depfile_text([(r.job.output, r.files_read) for r in done]), protected)
    except QuatconvError as exc:
        if depfile is not None:
            written = [file["path"] for r in done for file in r.record.get("files", [])]
            for path in written:
                try:
                    os.unlink(path)
                except OSError:
                    pass
            exc.args = (f"{exc}; the {len(done)} outputs of this run were removed",)
        raise


def _print_result(result: JobResult, to_stdout: bool, records: list[str]) -> None:
    for line in result.messages:
        click.echo(for_terminal(line), err=True)
    if result.skipped:
        return
    line = _dump(result.record)
    if to_stdout:
        click.echo(line, nl=False)
    else:
        records.append(line)
