"""Running `edt` in the test's own process, with its exit status and output."""

from __future__ import annotations

from edt_tether import cli


def run_edt(argv: list[str], capsys) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of ``edt ARGV`` (argparse's exits included)."""
    try:
        code = cli.main(argv)
    except SystemExit as exit_:
        code = exit_.code
    out, err = capsys.readouterr()
    return code, out, err
