"""``python -m peisplan.cli``: the same as the ``peisplan`` command."""

from .app import main

main()
