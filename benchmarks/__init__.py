"""Benchmarks: scripts that measure and print, never tests.

Each module ``benchmarks/NAME.py`` has a ``main()`` that runs its
measurements side by side in one process and prints them (with the figures
they are compared against). ``python -m benchmarks`` runs every module;
``python -m benchmarks NAME ...`` runs the ones named. Nothing here asserts
a timing: timings belong to reports, not to the test suite.
"""
