"""The file formats the command line reads besides peisplan's own: ``.pddl`` (LANGUAGE.md §16).

The reader lives in :mod:`peisplan.interop.pddl_import` and is imported the first time a ``.pddl``
file is read, so ``peisplan plan`` on peisplan files never loads unified-planning.
"""

from __future__ import annotations


def register_formats() -> None:
    from ..lang.formats import register

    def pddl_reader():
        from ..interop.pddl_import import PddlReader

        return PddlReader()

    register(".pddl", pddl_reader)
