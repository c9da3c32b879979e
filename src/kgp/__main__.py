"""``python -m kgp``: the same as the ``kgp`` command."""

from kgp.cli import main

main()
