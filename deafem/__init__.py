"""deafem: finite elements for dielectric elastomer actuators (DEAs) and the
boundary control of the flexible structures they drive.

SI units everywhere inside the package (m, N, Pa, V/m, F/m, J, s). Unit strings
such as ``"22.4 kV/mm"`` are accepted only at the configuration edge, through
:mod:`deafem.units`.
"""

__version__ = "0.1.0"

EPS0 = 8.8541878128e-12
"""Vacuum permittivity in F/m."""
