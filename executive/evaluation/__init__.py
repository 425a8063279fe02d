"""Evaluation, pure: numbers in, numbers and pictures out (numpy; matplotlib only in :mod:`.plots`).

:mod:`.metrics` evaluates a logged run (:func:`~executive.evaluation.metrics.evaluate_run`)
from :mod:`.smoothness`, :mod:`.tracking` and :mod:`.vessel`; :mod:`.paper` holds the
paper's tables as data; :mod:`.tables` and :mod:`.plots` build the comparison's text and
figures; :mod:`.keyframes` renders a scene through the world it is handed. Nothing here
runs a task or imports the simulator.
"""
