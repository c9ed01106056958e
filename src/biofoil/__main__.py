"""``python -m biofoil ...`` is the ``biofoil`` command."""

from .apps.cli import main

main()
