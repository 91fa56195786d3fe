"""Running the ``brdffit`` command in-process, as the CLI tests do."""

from brdffit.cli import main


def run(capsys, *argv):
    """``brdffit ARGV…``: (exit code, stdout, stderr); argparse's own exits give their code too."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err
