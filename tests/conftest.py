"""Shared fixtures."""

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
