"""``deafem bench``: the FE core on the reference stiffened plate.

Plate 25 x 12.5 x 0.4 mm, 25 x 13 x 4 quadratic hexahedra (grid lines at
y = 4.75 and 7.75 mm), x = 0 clamped; stiffener = top element layer over
4.75 < y < 7.75 mm (mu = 1e9 Pa, K = 2e9 Pa); elsewhere mu = 30 kPa,
K = 1000 mu, eps_r = 3.21; nominal field (0, 0, E) in the soft cells under
the strip, E to 20 MV/m in 5 equal steps, Newton to |r| <= 1e-8 |r_0| per
step. Prints DOFs, elements, per Newton iteration the assembly time
(residual + tangent) and the linear-solve time (factorization + solve),
iterations per step, total time and the tip deflection (mean u_z of the mesh
vertices on the x = 25 mm face). ``--vs felupe`` runs the identical problem
in FElupe in the same process, one after the other.

The default formulation is ``displacement``: it is the problem the reference
codes solved (tip 0.8788 mm). ``--formulation hybrid`` solves the same plate
with the hybrid elements (less locking, a larger deflection). ``--kernel numpy``
runs the NumPy element kernel instead of the compiled one (docs/performance.md).
"""

from __future__ import annotations

import json
import time

import numpy as np

from .fem.problem import Loads, Problem, Region
from .fem.space import HexSpace
from .materials import Material, NeoHookean, elastomer
from .solve.continuation import Continuation, ContinuationOptions, LoadPath
from .solve.linear import make_solver
from .solve.newton_iteration import NewtonOptions


def run_deafem_benchmark(
    *,
    element: str = "hex20",
    formulation: str = "displacement",
    solver: str = "auto",
    predictor: str = "tangent",
    steps: int = 5,
    field: float = 20e6,
    rtol: float = 1e-8,
    kernel: str | None = None,
) -> dict:
    """Solve the reference plate with deafem; return DOFs, iteration counts,
    per-iteration phase times (s) and the tip deflection (m)."""
    from .mesh import reference_benchmark_plate

    t_setup = time.perf_counter()
    plate = reference_benchmark_plate()
    space = HexSpace(plate.mesh, element)
    stiff = Material(NeoHookean(1e9, 2e9), None, "stiffener")
    soft = elastomer(3e4, bulk_ratio=1000.0, eps_r=3.21)
    regions = [
        Region("stiffener", plate.regions["stiffener_0"], stiff, "displacement"),
        Region("active", plate.regions["active"], soft, formulation, channel="field"),
        Region("cover", plate.regions["cover"], soft, formulation),
    ]
    clamp = space.facet_nodes(plate.boundaries["clamp"])
    lin = make_solver(solver)
    problem = Problem(space, regions, space.dofs_of(clamp), symmetric=lin.storage == "upper", kernel=kernel)
    path = LoadPath(Loads(s={"field": 0.0}), Loads(s={"field": field**2}))
    opts = ContinuationOptions(
        method="load",
        checkpoints=[((k + 1) / steps) ** 2 for k in range(steps)],
        initial_step=1.0,
        max_step=1.0,
        adaptive=False,
        predictor=predictor,
        newton=NewtonOptions(rtol=rtol),
    )
    cont = Continuation(problem, path, lin, opts)
    t_setup = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    states = list(cont.run())
    total = time.perf_counter() - t0
    if not cont.stop_reason.startswith("target reached"):
        raise RuntimeError(f"benchmark did not reach the target field: {cont.stop_reason}")
    u, _ = problem.expand(states[-1].x, None)
    far = np.intersect1d(space.nodes_where(lambda x, y, z: np.abs(x - 25e-3) < 1e-9), space.vertex_nodes)
    recs = [r for r in cont.records if r.factorization_s > 0]
    n_it = len(recs)
    asm = sum(r.assembly_s for r in cont.records)
    sol = sum(r.factorization_s + r.solve_s for r in cont.records)
    return {
        "code": f"deafem ({formulation}, {lin.name}, predictor {predictor}, {problem.kernels[0].kernel_name} kernel)",
        "dofs": problem.n_sys,
        "elements": space.nel,
        "iterations_per_step": [s.iterations for s in states[1:]],
        "newton_iterations": n_it,
        "assembly_s_per_iteration": asm / n_it,
        "solve_s_per_iteration": sol / n_it,
        "total_s": total,
        "setup_s": t_setup,
        "tip_deflection_m": float(u.reshape(-1, 3)[far, 2].mean()),
        "solver_timings": lin.timings.as_dict(),
    }


def format_table(rows: list[dict]) -> str:
    """A plain-text table of benchmark results."""
    head = (
        f"{'code':48s} {'DOFs':>7s} {'elems':>6s} {'iters/step':>14s} {'asm s/it':>9s} "
        f"{'solve s/it':>10s} {'asm %':>6s} {'total s':>8s} {'tip mm':>8s}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        share = 100 * r["assembly_s_per_iteration"] / (r["assembly_s_per_iteration"] + r["solve_s_per_iteration"])
        lines.append(
            f"{r['code'][:48]:48s} {r['dofs']:7d} {r['elements']:6d} "
            f"{'/'.join(str(i) for i in r['iterations_per_step']):>14s} "
            f"{r['assembly_s_per_iteration']:9.3f} {r['solve_s_per_iteration']:10.3f} {share:6.1f} "
            f"{r['total_s']:8.2f} {1e3 * r['tip_deflection_m']:8.4f}"
        )
    return "\n".join(lines)


def main(args) -> int:
    """CLI entry of ``deafem bench``."""
    rows = [
        run_deafem_benchmark(
            element=args.element,
            formulation=args.formulation,
            solver=args.solver,
            predictor=args.predictor,
            kernel=getattr(args, "kernel", None),
        )
    ]
    if args.vs == "felupe":
        from .bench_felupe import felupe_available, run_felupe_benchmark

        if not felupe_available():
            print("FElupe is not installed: pip install 'deafem[bench]'")
            return 2
        rows.append(run_felupe_benchmark(element=args.element))
    print(format_table(rows))
    if len(rows) == 2:
        print(f"speed-up (total time, FElupe / deafem): {rows[1]['total_s'] / rows[0]['total_s']:.2f}x")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return 0
