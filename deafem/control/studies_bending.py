"""Bending scenarios of the ``control`` study kind (Euler-Bernoulli beam,
dyadic perturbation observer, planners, tip-force law, finite-state baseline).

``SCENARIOS`` maps a scenario name to a :class:`~deafem.control.scenario.Scenario`.
"""

SCENARIOS: dict = {}
