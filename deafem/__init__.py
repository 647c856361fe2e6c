"""deafem: finite elements for dielectric elastomer actuators (DEAs) and the
boundary control of the flexible structures they drive.

SI units everywhere inside the package (m, N, Pa, V/m, F/m, J, s). Unit strings
such as ``"22.4 kV/mm"`` are accepted only at the configuration edge, through
:mod:`deafem.units`.
"""

__version__ = "0.1.0"


def _limit_openblas() -> None:
    """Run NumPy's OpenBLAS single-threaded (``DEAFEM_BLAS_THREADS`` overrides).

    deafem's kernels issue many small batched products and the controllers
    many small eigenproblems; OpenBLAS threads lose on both (measured 20 % on
    the element kernel, 20-90x on 161x161 eigenproblems on a shared 2-core
    machine). The kernel parallelizes over element chunks instead, and MKL
    PARDISO keeps its own threads."""
    import os

    n = os.environ.get("DEAFEM_BLAS_THREADS", "1")
    try:
        from threadpoolctl import ThreadpoolController

        ThreadpoolController().select(internal_api="openblas").limit(limits=int(n))
    except Exception:  # noqa: BLE001 - threadpoolctl missing or no OpenBLAS: nothing to limit
        pass


_limit_openblas()

EPS0 = 8.8541878128e-12
"""Vacuum permittivity in F/m."""
