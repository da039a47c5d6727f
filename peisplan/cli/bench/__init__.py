"""Benchmarks behind ``peisplan bench``: each prints JSON (timings are medians of repeated runs)."""

import os

#: The repository's root, where ``scenarios/`` and ``domains/`` are (benchmarks use the bundled files).
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
