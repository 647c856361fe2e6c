"""Beam PDE boundary controllers: plant models and simulators (twist wave
equation, Euler-Bernoulli bending, both with Kelvin-Voigt damping),
backstepping, tip and adaptive twist control, the dyadic perturbation
observer (DPO), trajectory planners and baselines.

Corrected equations: ``shared/design/controllers.md``. Units: SI, or the
seed's normalised units (a = 1, L = 1) where a study says so.
"""
