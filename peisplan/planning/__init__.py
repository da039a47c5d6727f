"""The planners: configurations (Chapter 4), configuration plans (Chapter 5), merged schedules (Chapter 6).

Pure: no I/O, no simulator. Imports only :mod:`peisplan.lang`, :mod:`peisplan.errors` and the
standard library.
"""
