"""The cli tier's one way to run a command: quatconv's click group in this process, through CliRunner.

No child process is started (tests/processes.py is the e2e tier's way, with real processes). The result is
click's: exit_code, stdout and stderr apart (and output, both as a terminal shows them).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from click.testing import CliRunner, Result

from quatconv.cli.main import cli


def invoke(
    *args: object,
    cwd: Path | str | None = None,
    stdin: bytes | str | None = None,
    env: Mapping[str, str | None] | None = None,
    prog_name: str | None = None,
    catch_exceptions: bool = False,
) -> Result:
    """`quatconv ARGS` in process. cwd: the working folder during the command (restored after); stdin:
    what the command reads from standard input; env: variables set (None: removed) for the command;
    prog_name: the name --help shows (click's default otherwise). An exception the command does not
    handle propagates (catch_exceptions=False), so a test fails with its traceback."""
    extra = {"prog_name": prog_name} if prog_name is not None else {}
    previous = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        return CliRunner().invoke(
            cli, [str(a) for a in args], input=stdin, env=env, catch_exceptions=catch_exceptions, **extra
        )
    finally:
        os.chdir(previous)


def convert(*args: object, **options) -> Result:
    """`quatconv convert ARGS` in process; options as for invoke."""
    return invoke("convert", *args, **options)


class AsProcess:
    """A CliRunner result under the names of a finished process (returncode, stdout, stderr), for tests
    that check an in-process run and a real one (tests/processes.py) in the same terms."""

    def __init__(self, result: Result) -> None:
        self.returncode, self.stdout, self.stderr = result.exit_code, result.stdout, result.stderr


# Every command with an Examples block in its --help, in the order tests/e2e/test_help_examples.py runs
# them: later examples use what earlier ones wrote (door.glb, arm.glb, anim/).
COMMANDS = [[], ["convert"], ["inspect"], ["plot"]]


def help_examples(*command: str) -> list[str]:
    """The lines of the Examples block of `quatconv COMMAND --help`."""
    lines = invoke(*command, "--help", prog_name="quatconv").output.splitlines()
    start = next(i for i, line in enumerate(lines) if line.strip().startswith("Example"))
    found = []
    for line in lines[start + 1 :]:
        if not line.strip():
            break
        found.append(line.strip())
    return found
