"""The language layer: reader, terms, task model, formulas, parser, lint and file loading.

Everything here follows LANGUAGE.md (``docs/language.md``) and imports nothing outside this
package, :mod:`peisplan.errors` and the standard library.
"""
