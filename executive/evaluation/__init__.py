"""Evaluation: pure metric functions over logged runs and the paper's published values.

:mod:`executive.evaluation.metrics` computes tracking, smoothness, effort and vessel figures
from arrays (numpy only, no simulator); :mod:`executive.evaluation.paper` holds the paper's
tables as data, keyed like :func:`executive.evaluation.metrics.evaluate_run`'s output.
"""
