"""Benchmark machinery: protocols, trial executors (processes, Ray), result tables, tuning.

Nothing else in loopfit imports this package; the scripts in the repository's ``bench/``
folder and the ``loopfit bench`` command stand on it.
"""
