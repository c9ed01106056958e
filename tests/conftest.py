"""Shared fixtures and helpers (``from conftest import invoke``)."""

import pytest


@pytest.fixture(autouse=True)
def _restore_logging():
    """The commands set the root logger's level and handler: put them back after each test."""
    import logging

    root = logging.getLogger()
    level, handlers = root.level, list(root.handlers)
    yield
    root.setLevel(level)
    root.handlers[:] = handlers


def invoke(*argv) -> tuple[int, str, str]:
    """Run ``biofoil ARGV`` in-process; (exit code, stdout, stderr)."""
    import contextlib
    import io

    from biofoil.apps.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
            pytest.raises(SystemExit) as exc:
        main([str(a) for a in argv])
    code = exc.value.code
    return (0 if code is None else code), out.getvalue(), err.getvalue()
