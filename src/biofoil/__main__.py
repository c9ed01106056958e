"""``python -m biofoil ...`` is the ``biofoil`` command."""

from .cli import main

main()
