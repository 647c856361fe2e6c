"""Continuation: adaptive load stepping and arc-length through limit points.

The load is a scalar parameter ``lam`` in [0, 1] along a :class:`LoadPath`
(a linear map between two :class:`~deafem.fem.problem.Loads`). For field
loading the path is linear in ``s = E0^2``, so the residual is affine in
``lam`` and ``dR/dlam`` is exact (docs/formulation.md §3.4).

* Load control: steps in ``lam`` that land on the requested checkpoints,
  cut on divergence, grown after easy convergence, with a tangent predictor
  from the last factorization.
* Arc-length (Keller's pseudo arc-length with a hyperplane corrector and a
  bordered solve that reuses one factorization per iteration): follows the
  path through limit points of ``lam`` (pull-in), which it reports.
* ``auto``: load control, switching to arc-length when load steps fail.

Every run ends with a stated :attr:`Continuation.stop_reason`.
The factorization's inertia is recorded at every converged state for
stability checks, counted without PARDISO's pivot perturbation when there was
one (:func:`~deafem.solve.stability.trusted_negative_count`); negative
eigenvalues are classified into physical ones (``State.n_negative``, the count
every verdict uses) and spurious modes of the hybrid element
(``State.n_spurious``; :mod:`deafem.solve.negative_modes`);
:meth:`Continuation.stability_summary` reports both and the corrected counts.
``Problem.extra_terms`` is the hook for perturbation or damping terms.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from ..fem.problem import Evaluation, Loads, Problem
from .negative_modes import CHECK_BULK_RATIO, classify_negative_modes, has_hybrid_regions
from .newton_iteration import IterationRecord, NewtonOptions, newton
from .stability import trusted_negative_count

log = logging.getLogger(__name__)

#: the polishing correction of a converged state is kept only when it lowers the residual
#: by this factor: a correction of a residual at the noise level is noise itself
POLISH_GAIN = 0.1


def equal_field_checkpoints(steps: int) -> list[float]:
    """Load factors ``lam = (k/n)^2`` of ``n`` equal field increments.

    The load factor is linear in the field squared (docs/formulation.md §3.4),
    so equal field steps are quadratic in ``lam``.

    Parameters
    ----------
    steps : int
        Number of equal field increments.

    Returns
    -------
    list of float
    """
    return [((k + 1) / steps) ** 2 for k in range(steps)]


def _interpolate(a: np.ndarray | None, b: np.ndarray | None, lam: float) -> np.ndarray | None:
    """``a + lam (b - a)`` of two optional vectors (a missing one counts as zeros)."""
    if a is None and b is None:
        return None
    a = np.zeros_like(b) if a is None else a
    b = a if b is None else b
    return a + lam * (b - a)


def _varies(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    """Whether two optional vectors differ (a missing one counts as zeros)."""
    if a is None and b is None:
        return False
    if a is None or b is None:
        return bool(np.any((b if a is None else a) != 0))
    return bool(np.any(a != b))


@dataclass
class LoadPath:
    """``loads(lam) = start + lam (end - start)`` for field squares, dead-load
    scale and prescribed DOF values.

    Attributes
    ----------
    start : Loads
        Loads at ``lam = 0`` (field squares (V/m)^2, dead-load scale,
        prescribed values m).
    end : Loads
        Loads at ``lam = 1``. A channel or prescribed vector missing at one end
        counts as zero there; tie offsets and the time step are not carried.
    """

    start: Loads
    end: Loads

    def loads(self, lam: float) -> Loads:
        """Load state at ``lam``.

        Parameters
        ----------
        lam : float
            Load factor (dimensionless; 0 at ``start``, 1 at ``end``).

        Returns
        -------
        Loads
            The interpolated field squares ((V/m)^2), dead-load scale and
            prescribed values (m), the interpolated tie offsets (m) and the
            path's time step (s).

        Raises
        ------
        ValueError
            When ``start`` and ``end`` have different time steps ``dt``.
        """
        chans = set(self.start.s) | set(self.end.s)
        s = {c: self.start.s.get(c, 0.0) + lam * (self.end.s.get(c, 0.0) - self.start.s.get(c, 0.0)) for c in chans}
        t = self.start.traction + lam * (self.end.traction - self.start.traction)
        p = _interpolate(self.start.prescribed, self.end.prescribed, lam)
        return Loads(
            s=s,
            traction=t,
            prescribed=p,
            tie_offset=_interpolate(self.start.tie_offset, self.end.tie_offset, lam),
            dt=self._dt(),
        )

    def _dt(self) -> float:
        """The time step of the path (s): a load path in ``lam`` cannot change it."""
        if self.start.dt != self.end.dt:
            raise ValueError(f"a load path cannot change the time step (dt {self.start.dt:g} s -> {self.end.dt:g} s)")
        return self.end.dt

    @property
    def prescribed_varies(self) -> bool:
        """Whether the prescribed DOF values or the tie offsets change along the
        path (a missing vector counts as zeros)."""
        return _varies(self.start.prescribed, self.end.prescribed) or _varies(
            self.start.tie_offset, self.end.tie_offset
        )

    def derivative(self, ev: Evaluation) -> np.ndarray:
        """``dR/dlam`` at the evaluated state (field and dead-load parts).

        Parameters
        ----------
        ev : Evaluation
            Evaluation at the state (its ``dr_ds`` and ``dr_dtraction``).

        Returns
        -------
        numpy.ndarray, shape (n,)
            Derivative of the residual with respect to ``lam`` over the state
            vector, N on displacement rows (prescribed values not included).
        """
        d = (self.end.traction - self.start.traction) * ev.dr_dtraction
        for c, v in ev.dr_ds.items():
            ds = self.end.s.get(c, 0.0) - self.start.s.get(c, 0.0)
            if ds:
                d = d + ds * v
        return d

    def field(self, lam: float, channel: str) -> float:
        """Nominal field magnitude (V/m) of ``channel`` at ``lam``.

        Parameters
        ----------
        lam : float
            Load factor.
        channel : str
            Field channel name.

        Returns
        -------
        float
            ``sqrt(s)`` of the channel at ``lam`` (0 for a negative or absent
            ``s``), V/m.
        """
        return math.sqrt(max(self.loads(lam).s.get(channel, 0.0), 0.0))


@dataclass
class ContinuationOptions:
    """Step control. ``checkpoints`` are values of ``lam`` that load control
    lands on exactly (e.g. equal field steps); ``initial_step`` is the first
    ``dlam``. ``method`` is ``"auto"``, ``"load"`` or ``"arclength"``.

    Attributes
    ----------
    method : str, optional
        ``"auto"`` (load control, switching to arc-length after
        ``switch_after_cuts`` failed steps; default), ``"load"`` or
        ``"arclength"``.
    checkpoints : list of float, optional
        Load factors that load control lands on exactly (1 is always added).
    initial_step : float, optional
        First load step ``dlam`` (arc-length: its arc-length equivalent).
    min_step : float, optional
        Smallest load step (arc length) before the run stops.
    max_step : float, optional
        Largest load step ``dlam`` (arc-length: ``sqrt(2)`` times it).
    adaptive : bool, optional
        Grow the load step after easy convergence.
    grow : float, optional
        Factor of the step after a step that took at most ``easy_iterations``.
    cut : float, optional
        Factor of the step after a failed step.
    easy_iterations : int, optional
        Newton iterations counted as easy convergence (load control).
    target_iterations : int, optional
        Newton iterations arc-length adapts its step to.
    switch_after_cuts : int, optional
        Failed load steps after which ``"auto"`` switches to arc-length.
    continue_after_limit : int, optional
        Arc-length steps taken past a limit point before the run stops.
    max_steps : int, optional
        Largest number of steps of a run.
    predictor : str, optional
        Load-control predictor: ``"tangent"`` (``x + dlam dx/dlam``),
        ``"secant"`` (through the last two states) or ``"none"``.
    predictor_fn : callable or None, optional
        Custom predictor ``f(state, lam_new, v) -> x_pred``; overrides
        ``predictor``.
    bifurcation : str, optional
        At a bifurcation found by load control: ``"switch"`` to the
        post-critical branch, follow the ``"primary"`` one, or ``"stop"``.
    imperfection : float or None, optional
        Amplitude of the branch-switching perturbation, m (max over the
        displacement DOFs); None: 1e-3 of the bounding-box diagonal.
    critical_tolerance : float, optional
        Relative tolerance on the load factor of located critical points.
    jump_ratio : float, optional
        A load step whose Newton correction exceeds this fraction of its
        displacement change has jumped and is cut (0: test off).
    exact_stability : bool, optional
        Factorize every converged state's own tangent before its stability is
        read, and polish the state by one Newton correction with it (default
        True; False: the last Newton iterate's factorization, which next to a
        critical point can miss a sign change; docs/formulation.md §3.7).
    classify_negative : bool, optional
        Classify negative eigenvalues of hybrid models into physical and
        spurious ones.
    check_bulk_ratio : float, optional
        ``K_c / mu`` of the displacement-formulation cross-check of that
        classification (dimensionless).
    newton : NewtonOptions, optional
        Options of the Newton corrector.

    Raises
    ------
    ValueError
        For an unknown ``method``, ``predictor`` or ``bifurcation``.
    """

    method: str = "auto"
    checkpoints: list[float] = field(default_factory=lambda: [1.0])
    initial_step: float = 0.1
    min_step: float = 1e-6
    max_step: float = 1.0
    adaptive: bool = True
    grow: float = 1.5
    cut: float = 0.5
    easy_iterations: int = 4
    target_iterations: int = 5
    switch_after_cuts: int = 3
    continue_after_limit: int = 4
    max_steps: int = 500
    predictor: str = "tangent"
    #: custom load-step predictor ``f(state, lam_new, v) -> x_pred`` (``v = dx/dlam``
    #: at ``state``), e.g. a bending predictor that carries rotations; overrides ``predictor``
    predictor_fn: Callable | None = None
    #: at a bifurcation found by load control: "switch" to the post-critical branch
    #: by a displacement perturbation in the critical mode, follow the "primary"
    #: (unstable) branch, or "stop"
    bifurcation: str = "switch"
    #: amplitude (m, max over the displacement DOFs) of the perturbation; None:
    #: 1e-3 of the model's bounding-box diagonal
    imperfection: float | None = None
    #: relative tolerance on the load factor of located critical points
    critical_tolerance: float = 1e-4
    #: a load step whose Newton correction exceeds this fraction of the step's displacement
    #: change has jumped (snap-through): it is cut (0 switches the test off)
    jump_ratio: float = 0.5
    exact_stability: bool = True
    #: classify negative eigenvalues of hybrid models into physical and spurious
    #: ones (docs/formulation.md §3.7); verdicts use the physical count
    classify_negative: bool = True
    #: K_c / mu of the displacement-formulation cross-check of that classification
    check_bulk_ratio: float = CHECK_BULK_RATIO
    newton: NewtonOptions = field(default_factory=NewtonOptions)

    def __post_init__(self):
        if self.method not in ("auto", "load", "arclength"):
            raise ValueError(f"method must be auto, load or arclength, got {self.method!r}")
        if self.predictor not in ("tangent", "secant", "none"):
            raise ValueError(f"predictor must be tangent, secant or none, got {self.predictor!r}")
        if self.bifurcation not in ("switch", "primary", "stop"):
            raise ValueError(f"bifurcation must be switch, primary or stop, got {self.bifurcation!r}")


@dataclass
class State:
    """A converged equilibrium state on the path.

    Attributes
    ----------
    step : int
        Step number (0 for the start).
    lam : float
        Load factor of the state.
    x : numpy.ndarray, shape (n,)
        State vector (m on displacement unknowns, Pa on pressures).
    evaluation : Evaluation
        The problem evaluated at ``x``.
    loads : Loads
        Load state at ``lam``.
    iterations : int
        Newton iterations the state took.
    method : str
        How it was reached: ``"start"``, ``"load"``, ``"arclength"``,
        ``"critical"`` or ``"limit"``.
    n_negative : int or None
        Physical negative eigenvalues of the tangent (None: not counted).
    records : list of IterationRecord
        The Newton iterations of the state.
    arc : float, optional
        Cumulative scaled arc length (dimensionless).
    det_sign : int or None, optional
        Sign of the tangent's determinant when the inertia is unknown.
    n_spurious : int, optional
        Negative eigenvalues classified as spurious hybrid-element modes.
    n_raw : int or None, optional
        All negative eigenvalues (physical and spurious); None until counted.
    """

    step: int
    lam: float
    x: np.ndarray
    evaluation: Evaluation
    loads: Loads
    iterations: int
    method: str
    n_negative: int | None
    records: list[IterationRecord]
    arc: float = 0.0  # cumulative scaled arc length
    det_sign: int | None = None  # sign of det of the tangent (when the inertia is unknown)
    #: negative eigenvalues classified as spurious modes of the hybrid element
    #: (``n_negative`` holds the physical ones)
    n_spurious: int = 0
    #: all negative eigenvalues (physical and spurious); None until counted
    n_raw: int | None = None


@dataclass
class LimitPoint:
    """A maximum of ``lam`` along the path, located by a parabola through the
    three states around it (``states``, their arc coordinates ``taus``).

    Attributes
    ----------
    lam : float
        Load factor at the limit point.
    tau : float
        Arc coordinate of the limit point (dimensionless).
    states : tuple of State
        The three states around the maximum.
    taus : tuple of float
        Their arc coordinates.
    state : State or None, optional
        Converged state at the limit (the tangent's load component ~ 0).
    """

    lam: float
    tau: float
    states: tuple
    taus: tuple
    state: State | None = None  # converged state at the limit (tangent's load component ~ 0)

    def interpolate(self, values) -> float:
        """Value at the limit point of a quantity given at the three states.

        Parameters
        ----------
        values : sequence of 3 floats
            The quantity at ``states`` (any unit).

        Returns
        -------
        float
            The parabola through ``(taus, values)`` evaluated at ``tau``, same
            unit.
        """
        c = np.polyfit(np.asarray(self.taus), np.asarray(values, dtype=float), 2)
        return float(np.polyval(c, self.tau))


class Continuation:
    """Follow the equilibrium path of ``problem`` along ``path``.

    Iterate :meth:`run` to receive converged :class:`State` objects. After
    the iteration ends, :attr:`stop_reason` says why, :attr:`limit_points`
    lists the limit points passed, and :attr:`records` holds every Newton
    iteration's timings. ``describe(lam)`` formats a load for messages.

    Parameters
    ----------
    problem : Problem
        The discrete problem.
    path : LoadPath
        Loads as a function of the load factor ``lam``.
    solver : object
        Linear solver (:func:`~deafem.solve.linear.make_solver`).
    options : ContinuationOptions or None, optional
        Step control (None: defaults).
    describe : callable or None, optional
        ``describe(lam) -> str`` for messages (None: "load factor ...").

    Raises
    ------
    ValueError
        If the prescribed values vary along ``path`` and the method is not
        ``"load"``.
    """

    def __init__(
        self,
        problem: Problem,
        path: LoadPath,
        solver,
        options: ContinuationOptions | None = None,
        *,
        describe: Callable[[float], str] | None = None,
    ):
        self.problem = problem
        self.path = path
        self.solver = solver
        self.opt = options or ContinuationOptions()
        self.describe = describe or (lambda lam: f"load factor {lam:.6g}")
        self.stop_reason: str | None = None
        self.limit_points: list[LimitPoint] = []
        self.critical_points: list = []  # CriticalPoint (deafem.solve.stability)
        self.records: list[IterationRecord] = []
        self.failed_attempts = 0
        #: counts of the stability bookkeeping (see :meth:`stability_summary`)
        self.stability_counts = {
            "counted_states": 0,
            "perturbed_factorizations": 0,
            "corrected_counts": 0,
            "classified_states": 0,
            "states_with_spurious": 0,
            "max_spurious": 0,
            "count_sources": {},
        }
        self._last_verdict: tuple | None = None  # (raw count, spurious count) of the last classified state
        if self.opt.method != "load" and path.prescribed_varies:
            raise ValueError("arc-length continuation needs constant prescribed displacements; use method='load'")

    # -- helpers --------------------------------------------------------
    def _newton(self, x0, lam, r_ref, *, patient: bool = False):
        """Newton at ``lam`` from ``x0``; ``patient`` turns the stall test off (a state
        perturbed off its branch may wander for a while before it converges)."""
        opts = dataclasses.replace(self.opt.newton, stall_iterations=0) if patient else self.opt.newton
        res = newton(self.problem, self.path.loads(lam), x0, self.solver, options=opts, r_ref=r_ref)
        self.records.extend(res.records)
        return res

    def _negative(self) -> int | None:
        """Negative eigenvalues of the factorization the solver holds (trusted count)."""
        c = trusted_negative_count(self.solver, self.problem)
        sc = self.stability_counts
        sc["counted_states"] += 1
        sc["count_sources"][c.source] = sc["count_sources"].get(c.source, 0) + 1
        if c.perturbed_pivots:
            sc["perturbed_factorizations"] += 1
        if c.corrected and c.negative != c.reported:
            sc["corrected_counts"] += 1
        return c.negative

    def _assign(self, state: State, raw: int | None) -> None:
        """Set the counts of ``state`` from its raw negative-eigenvalue count: the
        physical ones in ``n_negative``, the spurious ones in ``n_spurious``. A
        hybrid state with negative eigenvalues is classified, unless the last
        classified state had the same raw count (its classification is kept)."""
        state.n_raw = raw
        state.n_negative = raw
        state.n_spurious = 0
        if not raw or not self.opt.classify_negative or not has_hybrid_regions(self.problem):
            return
        if self._last_verdict is not None and self._last_verdict[0] == raw:
            spurious = self._last_verdict[1]
        else:
            try:
                v = classify_negative_modes(
                    self.problem,
                    state.x,
                    state.loads,
                    tangent=self._system_tangent(state),
                    ratio=self.opt.check_bulk_ratio,
                )
            except Exception as exc:  # noqa: BLE001 - keep the raw (conservative) count
                log.warning("classification of the negative eigenvalues failed (%s); all counted physical", exc)
                return
            self.stability_counts["classified_states"] += 1
            spurious = (
                v.spurious if v.negative == raw else max(0, raw - (v.physical if v.physical is not None else raw))
            )
            self._last_verdict = (raw, spurious)
        state.n_spurious = spurious
        state.n_negative = raw - spurious
        if spurious:
            sc = self.stability_counts
            sc["states_with_spurious"] += 1
            sc["max_spurious"] = max(sc["max_spurious"], spurious)

    def stability_summary(self) -> dict:
        """JSON-ready stability bookkeeping of the run: states counted, factorizations
        with perturbed pivots and counts corrected for them, states classified and
        those with spurious negative eigenvalues (the largest number), count sources.

        Returns
        -------
        dict
            ``counted_states``, ``perturbed_factorizations``,
            ``corrected_counts``, ``classified_states``,
            ``states_with_spurious``, ``max_spurious`` (ints) and
            ``count_sources`` (source -> number of counts).
        """
        return {k: (dict(v) if isinstance(v, dict) else v) for k, v in self.stability_counts.items()}

    def _stability(self, state: State) -> tuple:
        """(negative eigenvalue count, determinant sign) of the tangent at ``state``."""
        if state.n_negative is None and state.det_sign is None:
            self._factorized_at(state)
            if state.n_negative is None:
                state.det_sign = self.solver.determinant_sign()
        return state.n_negative, state.det_sign

    _fact_state: State | None = None

    def _factorized_at(self, state: State) -> None:
        """Make sure the solver holds a factorization at (or next to) ``state``:
        the last Newton iteration's one when ``state`` came from it, else a new one."""
        if self._fact_state is not state:
            ev = state.evaluation
            if ev.tangent is None:
                ev = self.problem.evaluate(state.x, state.loads, tangent=True)
                state.evaluation = ev
            self.solver.factorize(ev.tangent)
            self._assign(state, self._negative())
            if state.n_negative is None:  # no inertia (SuperLU): the determinant's sign at the state
                state.det_sign = self.solver.determinant_sign()
            self._fact_state = state

    def _exact_state(self, state: State) -> None:
        """Factorize the tangent of the converged ``state`` itself, read its stability
        from that factorization, and polish the state by one Newton correction with
        it: ``x <- x - K(x)^-1 R(x)``, kept when the residual falls tenfold (the polished
        state's residual replaces the evaluation's; its tangent and condensed data
        stay those of ``x``, which the correction moves by the size of the converged
        error). Newton may stop at its round-off floor ``1e-13 F`` after one
        iteration from an exact predictor; along a soft bending mode that floor is
        loose, and the correction removes the error it leaves
        (docs/formulation.md §3.7)."""
        self._fact_state = None
        self._factorized_at(state)
        ev = state.evaluation
        if ev.tangent is None:
            return
        try:
            dx = self.problem.solve_increment(ev, self.solver, -ev.residual)
        except Exception as exc:  # noqa: BLE001 - a singular tangent: keep the Newton state
            log.debug("no polishing correction (%s)", exc)
            return
        if not np.all(np.isfinite(dx)):
            return
        x = state.x + dx
        try:
            ev_new = self.problem.evaluate(x, state.loads, tangent=False)
        except FloatingPointError:
            return
        norm = self.problem.norm
        if not norm(ev_new.residual) < POLISH_GAIN * norm(ev.residual):
            # at the noise level the residual falls or rises by chance, and the correction
            # would add the factorization's amplified round-off (e.g. break a mirror symmetry)
            return
        ev_new.tangent = ev.tangent
        ev_new.condensed = ev.condensed
        state.x = x
        state.evaluation = ev_new
        self.polished_states += 1

    polished_states: int = 0

    def _converged_state(self, state: State) -> State:
        """Register a new converged state whose last Newton iteration factorized
        the tangent next to it (or, for zero iterations, nothing)."""
        self._fact_state = state if state.iterations > 0 else None
        if state.n_negative is not None and state.n_raw is None:
            self._assign(state, state.n_negative)
        if state.iterations > 0 and state.n_negative is None:
            state.det_sign = self.solver.determinant_sign()
        return state

    def _tangent_direction(self, state: State) -> np.ndarray:
        """``v = dx/dlam`` on the path at ``state`` from ``K v = -dR/dlam``."""
        self._factorized_at(state)
        return self.problem.solve_increment(state.evaluation, self.solver, -self.path.derivative(state.evaluation))

    # -- driver ---------------------------------------------------------
    def run(self, x0: np.ndarray | None = None, lam0: float = 0.0) -> Iterator[State]:
        """Generate converged states from ``lam0`` (the first yielded state is
        the equilibrium at ``lam0``) until the target ``lam = 1``, a limit
        point (plus ``continue_after_limit`` steps), or a step below minimum.

        Parameters
        ----------
        x0 : numpy.ndarray or None, optional
            Initial guess of the state at ``lam0`` (None: the undeformed state).
        lam0 : float, optional
            Load factor to start from; default 0.

        Yields
        ------
        State
            Each converged state, in path order; :attr:`stop_reason` is set
            when the generator ends.
        """
        opt = self.opt
        x0 = self.problem.initial_state() if x0 is None else x0
        res = self._newton(x0, lam0, None)
        if not res.converged:
            self.stop_reason = f"no equilibrium at the start ({self.describe(lam0)}): {res.reason}"
            return
        state = self._converged_state(
            State(0, lam0, res.x, res.evaluation, self.path.loads(lam0), res.iterations, "start", None, res.records)
        )
        if res.iterations:
            self._assign(state, self._negative())
        yield state
        method = "arclength" if opt.method == "arclength" else "load"
        yield from (self._load_control(state) if method == "load" else self._arclength(state, None, None))

    def _load_control(self, state: State) -> Iterator[State]:
        opt = self.opt
        checkpoints = sorted(c for c in opt.checkpoints if c > state.lam + 1e-14)
        if not checkpoints or checkpoints[-1] < 1.0 - 1e-14:
            checkpoints.append(1.0)
        dlam = min(opt.initial_step, opt.max_step)
        prev: State | None = None
        cuts = 0
        while True:
            if state.lam >= 1.0 - 1e-14:
                self.stop_reason = f"target reached ({self.describe(state.lam)})"
                return
            if state.step >= opt.max_steps:
                self.stop_reason = f"maximum number of steps ({opt.max_steps}) reached at {self.describe(state.lam)}"
                return
            nxt = next(c for c in checkpoints if c > state.lam + 1e-14)
            lam_new = min(state.lam + dlam, nxt)
            if nxt - lam_new < 1e-3 * dlam:
                lam_new = nxt
            step = lam_new - state.lam
            # predictor
            dR = self.path.derivative(state.evaluation)
            r_ref = self.problem.norm(step * dR)
            if opt.predictor_fn is not None:
                x_pred = opt.predictor_fn(state, lam_new, self._tangent_direction(state))
            elif opt.predictor == "tangent":
                x_pred = state.x + step * self._tangent_direction(state)
            elif opt.predictor == "secant" and prev is not None and state.lam > prev.lam:
                x_pred = state.x + (state.x - prev.x) * (step / (state.lam - prev.lam))
            else:
                x_pred = state.x
            if self.path.prescribed_varies:
                r_ref = self.problem.norm(
                    self.problem.evaluate(state.x, self.path.loads(lam_new), tangent=False).residual
                )
            self._hook("begin_step", state, step)
            res = self._newton(x_pred, lam_new, r_ref if r_ref > 0 else None)
            self._fact_state = None
            if res.converged and self._jumped(state, x_pred, res.x):
                res.converged = False
                res.reason = (
                    f"the step jumped: Newton's correction exceeds {opt.jump_ratio:g} of the step's "
                    "displacement change (a snap-through or another branch)"
                )
            if res.converged:
                cuts = 0
                new = self._converged_state(
                    State(
                        state.step + 1,
                        lam_new,
                        res.x,
                        res.evaluation,
                        self.path.loads(lam_new),
                        res.iterations,
                        "load",
                        self._negative() if res.iterations else None,
                        res.records,
                        arc=state.arc + step,
                    )
                )
                if new.iterations == 0 or opt.exact_stability:
                    # the stability of the converged state from its own tangent: the last Newton
                    # factorization (of the iterate before it) can miss a sign change next to a
                    # critical point; the same factorization then gives the next exact predictor
                    self._exact_state(new)
                old_s, new_s = self._stability(state), self._stability(new)
                lost = (old_s[0] is not None and new_s[0] is not None and new_s[0] > old_s[0]) or (
                    old_s[0] is None and old_s[1] is not None and new_s[1] is not None and new_s[1] != old_s[1]
                )
                if lost and old_s[0] is not None:
                    cp = self._critical(state, new)
                    if cp is not None and cp.kind == "bifurcation":
                        self.critical_points.append(cp)
                        log.info("bifurcation at %s", self.describe(cp.lam))
                        if opt.bifurcation == "stop":
                            self.stop_reason = (
                                f"bifurcation at {self.describe(cp.lam)} (negative eigenvalues "
                                f"{cp.n_negative[0]} -> {cp.n_negative[1]}); stopped as requested"
                            )
                            return
                        if opt.bifurcation == "switch":
                            switched = self._switch_branch(cp, lam_new, old_s[0], state)
                            if switched is not None:
                                new = switched
                                cp.branch = "post-critical (perturbed in the critical mode)"
                        lost = False
                    elif cp is not None and not (self.critical_points and self.critical_points[-1].kind == "limit"):
                        # the same limit point met again by a shorter step is not recorded twice;
                        # arc-length locates it precisely afterwards
                        self.critical_points.append(cp)
                if lost:
                    # a load step cannot pass a limit point: a "converged" state past it
                    # belongs to another branch (or the step jumped over the limit)
                    res.reason = (
                        f"stability changed in the step (negative eigenvalues {old_s[0]} -> "
                        f"{new_s[0]}): a critical point lies inside it"
                    )
                    self._fact_state = None
                else:
                    self._hook("end_step", new, step)
                    if self._unit is None:
                        self._set_scale(new, state)
                    prev, state = state, new
                    yield state
                    if opt.adaptive and res.iterations <= opt.easy_iterations:
                        dlam = min(dlam * opt.grow, opt.max_step)
                    continue
            # failure: cut
            self.failed_attempts += 1
            log.info("load step to %s failed (%s); cutting", self.describe(lam_new), res.reason)
            cuts += 1
            dlam = step * opt.cut
            stepwise = any(hasattr(t, "begin_step") for t in self.problem.extra_terms)
            if opt.method == "auto" and cuts >= opt.switch_after_cuts and prev is not None and not stepwise:
                log.info("switching to arc-length at %s", self.describe(state.lam))
                yield from self._arclength(state, prev, dlam)
                return
            if dlam < opt.min_step:
                self.stop_reason = (
                    f"step below minimum at {self.describe(state.lam)}: the load step {step:.3g} failed ({res.reason})"
                )
                return

    _unit: float | None = None

    def _jumped(self, state: State, x_pred: np.ndarray, x_new: np.ndarray) -> bool:
        """Whether the corrector went far from the predictor: ``|x_new - x_pred| > jump_ratio
        |x_new - state.x|`` (displacements). A load step that converges on a branch far
        from the predicted one has jumped over a limit point (snap-through) or to another
        branch; the step is then cut, and after repeated cuts arc-length follows the path.
        Without a predicted direction (``x_pred == state.x``) the test does not apply, nor
        when the solver reports the tangent's stability (inertia or determinant sign): a
        step over a limit or bifurcation point then changes it and is handled as such (the
        jump test would cut the steps next to a bifurcation instead of letting them locate it)."""
        r = self.opt.jump_ratio
        if not r or self._stability_reported():
            return False
        pred = float(np.linalg.norm(self._u(x_pred - state.x)))
        if pred == 0.0:
            return False  # no predicted direction (first step): nothing to jump from
        inc = float(np.linalg.norm(self._u(x_new - state.x)))
        return inc > 0 and float(np.linalg.norm(self._u(x_new - x_pred))) > r * inc

    def _stability_reported(self) -> bool:
        """Whether the solver's last factorization tells the tangent's stability."""
        if self.solver.inertia() is not None:
            return True
        sign = getattr(self.solver, "determinant_sign", None)
        try:
            return sign is not None and sign() is not None
        except Exception:  # noqa: BLE001 - a solver without the sign simply does not report it
            return False

    def _hook(self, name: str, state: State, step: float) -> None:
        """Call ``name(state, step)`` on the problem's extra terms that define it
        (e.g. viscous stabilization needs the last converged state and the step)."""
        for term in self.problem.extra_terms:
            fn = getattr(term, name, None)
            if fn is not None:
                fn(state, step)

    def _system_tangent(self, state: State):
        ev = state.evaluation
        if ev.tangent is None:
            ev = self.problem.evaluate(state.x, state.loads, tangent=True)
            state.evaluation = ev
        return ev.tangent

    def _critical_pair(self, state: State, avoid_spurious: bool) -> tuple[float, np.ndarray]:
        """The eigenvalue of least magnitude of the tangent at ``state`` (restricted
        to the displacement unknowns for a saddle point) and its vector over the
        linear-system unknowns; with ``avoid_spurious``, among the modes whose shape
        is not suspicious of a spurious mode (:mod:`deafem.solve.negative_modes`)."""
        from .negative_modes import mode_is_suspicious
        from .stability import constrained_eigenpairs, critical_eigenvalue

        prob = self.problem
        K = self._system_tangent(state)
        if not prob.n_p and not avoid_spurious:
            mu, phi, _ = critical_eigenvalue(K, prob.symmetric)
            return mu, phi
        ep = constrained_eigenpairs(K, prob, k=(state.n_raw or 0) + 4)
        order = np.argsort(np.abs(ep.values))
        if avoid_spurious:
            keep = [j for j in order if not mode_is_suspicious(prob, state.x, state.loads, ep.vectors[: prob.n_u, j])]
            order = keep or list(order)
        j = int(order[0])
        return float(ep.values[j]), ep.vectors[:, j]

    def _critical(self, a: State, b: State):
        """Locate (regula falsi on the critical eigenvalue, equilibrium solved at
        each trial load) and classify the critical point between the stable
        state ``a`` and the state ``b`` with more negative eigenvalues. When
        spurious negative eigenvalues are about, the critical mode is sought among
        the modes not suspicious of being spurious."""
        from .stability import CriticalPoint, classify

        prob = self.problem
        avoid = bool(a.n_spurious or b.n_spurious)
        try:
            # the mode that goes critical is the lowest one of the stable state a: its
            # angle with the load direction tells a limit point from a bifurcation
            mu_a, phi_a = self._critical_pair(a, avoid)
            mu_b, _ = self._critical_pair(b, avoid)
        except Exception as exc:  # noqa: BLE001 - eigen-solver trouble: report, do not crash
            log.warning("eigenvalue analysis failed (%s)", exc)
            return None
        kind, cos = classify(phi_a[: prob.n_u], self.path.derivative(a.evaluation)[: prob.n_u])
        if kind == "limit":
            mode = phi_a / np.max(np.abs(phi_a[: prob.n_u]))
            cp = CriticalPoint(
                kind=kind,
                lam=b.lam,
                lam_tolerance=b.lam - a.lam,
                mode=mode,
                eigenvalue=mu_a,
                load_cosine=cos,
                n_negative=(a.n_negative, b.n_negative),
            )
            cp.state = a
            return cp
        # bifurcation: regula falsi on the critical eigenvalue along the primary path
        # (equilibrium solved from the stable side: b may lie on another branch)
        lo = (a.lam, mu_a, a.x)
        hi = (b.lam, mu_b)
        best = (a, phi_a, mu_a)
        v = self._tangent_direction(a)
        tol = self.opt.critical_tolerance * max(abs(b.lam), 1e-12)
        for _ in range(12):
            if not (lo[1] > 0 > hi[1]) or hi[0] - lo[0] <= tol:
                break
            lam_t = lo[0] + (hi[0] - lo[0]) * lo[1] / (lo[1] - hi[1])
            lam_t = min(max(lam_t, lo[0] + 0.05 * (hi[0] - lo[0])), hi[0] - 0.05 * (hi[0] - lo[0]))
            res = self._newton(a.x + (lam_t - a.lam) * v, lam_t, None)
            self._fact_state = None
            if not res.converged:
                break
            st = State(
                a.step,
                lam_t,
                res.x,
                res.evaluation,
                self.path.loads(lam_t),
                res.iterations,
                "critical",
                None,
                res.records,
            )
            try:
                mu_t, phi_t = self._critical_pair(st, avoid)
            except Exception as exc:  # noqa: BLE001 - keep the bracket found so far
                log.warning("eigenvalue analysis failed (%s)", exc)
                break
            best = (st, phi_t, mu_t)
            if mu_t > 0:
                lo = (lam_t, mu_t, res.x)
            else:
                hi = (lam_t, mu_t)
        st, phi, mu = best
        kind, cos = classify(phi[: prob.n_u], self.path.derivative(st.evaluation)[: prob.n_u])
        mode = phi / np.max(np.abs(phi[: prob.n_u]))
        cp = CriticalPoint(
            kind=kind,
            lam=0.5 * (lo[0] + hi[0]),
            lam_tolerance=0.5 * (hi[0] - lo[0]),
            mode=mode,
            eigenvalue=mu,
            load_cosine=cos,
            n_negative=(a.n_negative, b.n_negative),
        )
        cp.state = st
        return cp

    def _switch_branch(self, cp, lam_new: float, n_stable: int, state: State):
        """Perturb the located critical state along the mode (amplitudes
        ``imperfection x 1, 10, 100, 1000``, both signs) and solve at
        ``lam_new``; return the first state on a branch with no more negative
        eigenvalues than before the critical point (None if none is found)."""
        prob = self.problem
        amp = self.opt.imperfection
        if amp is None:
            X = prob.space.node_coords
            amp = 1e-3 * float(np.linalg.norm(X.max(axis=1) - X.min(axis=1)))
        full = np.zeros(prob.n)
        full[: prob.n_u] = cp.mode[: prob.n_u]  # displacements only (a saddle point's multipliers follow)
        base = cp.state.x if getattr(cp, "state", None) is not None else state.x
        # growing amplitudes, both signs: a small perturbation may fall back onto the
        # (unstable) primary branch when the step ends well past the critical load
        for a in [sgn * amp * 10.0**j for j in range(4) for sgn in (1.0, -1.0)]:
            res = self._newton(base + a * full, lam_new, None, patient=True)
            self._fact_state = None
            if not res.converged:
                continue
            new = self._converged_state(
                State(
                    state.step + 1,
                    lam_new,
                    res.x,
                    res.evaluation,
                    self.path.loads(lam_new),
                    res.iterations,
                    "load",
                    self._negative() if res.iterations else None,
                    res.records,
                    arc=state.arc + (lam_new - state.lam),
                )
            )
            if new.iterations == 0:
                self._factorized_at(new)
            n_new = self._stability(new)[0]
            if n_new is not None and n_new <= n_stable:
                cp.amplitude = a
                return new
        return None

    def _set_scale(self, new: State, old: State) -> None:
        dlam = new.lam - old.lam
        dx = float(np.linalg.norm(self._u(new.x - old.x)))
        self._unit = dx / dlam if dlam > 0 and dx > 0 else 1.0

    def _u(self, v):
        """Displacement part of a state-like vector: arc lengths are measured
        in (u, lam) only (pressures have other units and follow u)."""
        return v[: self.problem.n_u]

    def _dot(self, a, b) -> float:
        U = self._unit or 1.0
        return float(self._u(a) @ self._u(b)) / U**2

    def _norm2(self, dx, dlam):
        return self._dot(dx, dx) + dlam**2

    def _arclength(self, state: State, prev: State | None, dlam_hint: float | None) -> Iterator[State]:
        opt = self.opt
        if self._unit is None:
            v0 = self._tangent_direction(state)
            self._unit = float(np.linalg.norm(self._u(v0))) or 1.0
        if prev is not None:
            dl = 0.5 * math.sqrt(self._norm2(state.x - prev.x, state.lam - prev.lam))
        else:
            dl = math.sqrt(1.0 + 1.0) * (dlam_hint or opt.initial_step)
        dl_max = math.sqrt(2.0) * opt.max_step
        dl_min = opt.min_step
        t_prev = None
        if prev is not None:
            t_prev = (state.x - prev.x, state.lam - prev.lam)
        history = [state] if prev is None else [prev, state]
        limit_seen_at = None
        while True:
            if state.step >= opt.max_steps:
                self.stop_reason = f"maximum number of steps ({opt.max_steps}) reached at {self.describe(state.lam)}"
                return
            # tangent at the current state, oriented along the previous direction
            v = self._tangent_direction(state)
            nrm = math.sqrt(self._dot(v, v) + 1.0)
            tx, tl = v / nrm, 1.0 / nrm
            if t_prev is not None:
                dot = self._dot(tx, t_prev[0]) + tl * t_prev[1]
                if dot < 0:
                    tx, tl = -tx, -tl
            elif tl < 0:
                tx, tl = -tx, -tl
            # final exact step onto the target when the predictor would pass it
            if tl > 0 and state.lam + dl * tl >= 1.0:
                lam_t = 1.0
                r_ref = self.problem.norm((lam_t - state.lam) * self.path.derivative(state.evaluation))
                x_pred = state.x + (lam_t - state.lam) * v
                res = self._newton(x_pred, lam_t, r_ref or None)
                self._fact_state = None
                if res.converged:
                    new = self._converged_state(
                        State(
                            state.step + 1,
                            lam_t,
                            res.x,
                            res.evaluation,
                            self.path.loads(lam_t),
                            res.iterations,
                            "load",
                            self._negative() if res.iterations else None,
                            res.records,
                            arc=state.arc + dl,
                        )
                    )
                    yield new
                    self.stop_reason = f"target reached ({self.describe(lam_t)})"
                    return
                dl *= opt.cut
                if dl < dl_min:
                    self.stop_reason = f"step below minimum at {self.describe(state.lam)}: {res.reason}"
                    return
                continue
            x_pred = state.x + dl * tx
            lam_pred = state.lam + dl * tl
            ok, x, lam, iters, recs, ev, reason = self._arc_corrector(x_pred, lam_pred, tx, tl, dl)
            self._fact_state = None
            if not ok:
                self.failed_attempts += 1
                dl *= opt.cut
                log.info("arc-length step failed (%s); dl -> %.3g", reason, dl)
                if dl < dl_min:
                    self.stop_reason = (
                        f"step below minimum at {self.describe(state.lam)}: the arc-length step failed ({reason})"
                    )
                    return
                continue
            new = self._converged_state(
                State(
                    state.step + 1,
                    lam,
                    x,
                    ev,
                    self.path.loads(lam),
                    iters,
                    "arclength",
                    self._negative(),
                    recs,
                    arc=state.arc + dl,
                )
            )
            if opt.exact_stability:
                self._exact_state(new)
            t_prev = (new.x - state.x, new.lam - state.lam)
            history.append(new)
            prev, state = state, new
            yield state
            # limit point: lam increased into the previous state and decreases now
            if len(history) >= 3 and limit_seen_at is None:
                a, b, c = history[-3], history[-2], history[-1]
                if b.lam > a.lam and b.lam > c.lam:
                    self.limit_points.append(self._refine_limit(a, b, c))
                    self._classify_limit(self.limit_points[-1], b)
                    limit_seen_at = state.step
                    log.info("limit point at %s", self.describe(self.limit_points[-1].lam))
            if limit_seen_at is not None and state.step - limit_seen_at >= opt.continue_after_limit:
                lp = self.limit_points[-1]
                self.stop_reason = (
                    f"limit point at {self.describe(lp.lam)}; continued "
                    f"{state.step - limit_seen_at + 1} steps past it to {self.describe(state.lam)}"
                )
                return
            if state.lam <= 0.0:
                self.stop_reason = f"path returned to zero load after the limit point ({self.describe(state.lam)})"
                return
            # adapt the arc length
            factor = math.sqrt(opt.target_iterations / max(iters, 1))
            dl = min(max(dl * min(max(factor, 0.5), 2.0), dl_min), dl_max)

    def _classify_limit(self, lp: LimitPoint, near: State) -> None:
        """Record the limit point ``lp`` found by arc-length as a critical point,
        classified by its mode (the eigenvector of the tangent's eigenvalue of
        least magnitude at the located state), unless load control has already
        recorded it."""
        from .stability import CriticalPoint, classify

        if any(c.kind == "limit" for c in self.critical_points):
            return
        st = lp.state or near
        try:
            mu, phi = self._critical_pair(st, bool(st.n_spurious or near.n_spurious))
        except Exception as exc:  # noqa: BLE001 - eigen-solver trouble: report, do not crash
            log.warning("eigenvalue analysis at the limit point failed (%s)", exc)
            return
        kind, cos = classify(phi[: self.problem.n_u], self.path.derivative(st.evaluation)[: self.problem.n_u])
        mode = phi / np.max(np.abs(phi[: self.problem.n_u]))
        cp = CriticalPoint(
            kind=kind,
            lam=lp.lam,
            lam_tolerance=abs(lp.lam - near.lam),
            mode=mode,
            eigenvalue=mu,
            load_cosine=cos,
            n_negative=(near.n_negative, near.n_negative),
        )
        cp.state = st
        self.critical_points.append(cp)

    def _arc_corrector(self, x, lam, tx, tl, dl):
        """Newton on R(x, lam) = 0 with the hyperplane constraint orthogonal
        to the predictor direction (bordered solve with one factorization)."""
        opt = self.opt.newton
        recs = []
        x0, lam0 = x.copy(), lam
        r_ref = None
        for it in range(opt.max_iter + 1):
            t0 = time.perf_counter()
            loads = self.path.loads(lam)
            try:
                ev = self.problem.evaluate(x, loads, tangent=True)
            except FloatingPointError as exc:
                return False, x, lam, it, recs, None, str(exc)
            rec = IterationRecord(residual_norm=self.problem.norm(ev.residual), assembly_s=time.perf_counter() - t0)
            recs.append(rec)
            self.records.append(rec)
            rn = rec.residual_norm
            if r_ref is None:
                r_ref = max(rn, self.problem.norm(dl * tl * self.path.derivative(ev)))
            if not math.isfinite(rn):
                return False, x, lam, it, recs, ev, "residual is not finite"
            if rn <= max(opt.rtol * r_ref, opt.atol) and it > 0:
                # the solver holds K at the previous iterate (next to the solution)
                return True, x, lam, it, recs, ev, "converged"
            if it == opt.max_iter:
                break
            t0 = time.perf_counter()
            try:
                self.solver.factorize(ev.tangent)
            except Exception as exc:  # noqa: BLE001 - singular at an exact limit point
                return False, x, lam, it, recs, ev, str(exc)
            rec.factorization_s = time.perf_counter() - t0
            t0 = time.perf_counter()
            ab = self.problem.solve_increment(
                ev, self.solver, np.column_stack([-ev.residual, -self.path.derivative(ev)])
            )
            rec.solve_s = time.perf_counter() - t0
            a, b = ab[:, 0], ab[:, 1]
            cons = self._dot(tx, x - x0) + tl * (lam - lam0)
            denom = tl + self._dot(tx, b)
            if denom == 0 or not math.isfinite(denom):
                return False, x, lam, it, recs, ev, "singular bordered system"
            dlam = -(cons + self._dot(tx, a)) / denom
            x = x + a + dlam * b
            lam = lam + dlam
        return False, x, lam, opt.max_iter, recs, ev, f"no convergence in {opt.max_iter} iterations"

    def _unit_tangent(self, state: State, ref) -> tuple[np.ndarray, float]:
        """Unit path tangent (scaled norm) at ``state``, oriented along ``ref``."""
        v = self._tangent_direction(state)
        nrm = math.sqrt(self._dot(v, v) + 1.0)
        tx, tl = v / nrm, 1.0 / nrm
        if self._dot(tx, ref[0]) + tl * ref[1] < 0:
            tx, tl = -tx, -tl
        return tx, tl

    def _refine_limit(self, a: State, b: State, c: State, tol: float = 1e-7) -> LimitPoint:
        """Locate the limit point between ``a`` and ``c`` as the state where the
        load component of the path tangent vanishes (regula falsi on the
        arc-length step from the bracketing state); falls back to a parabola
        through ``a, b, c`` if a corrector fails."""
        lp = self._locate(a, b, c)
        ref = (c.x - a.x, c.lam - a.lam)
        tangents = {id(S): self._unit_tangent(S, ref) for S in (a, b, c)}
        tb = tangents[id(b)][1]
        S0, S1 = (a, b) if tb < 0 else (b, c)
        tx0, tl0 = tangents[id(S0)]
        d_lo, f_lo = 0.0, tl0
        d_hi = math.sqrt(self._norm2(S1.x - S0.x, S1.lam - S0.lam))
        f_hi = tangents[id(S1)][1]
        best = None
        for _ in range(12):
            if not (f_lo > 0 > f_hi):
                break
            d = d_lo - f_lo * (d_hi - d_lo) / (f_hi - f_lo)
            ok, x, lam, iters, recs, ev, reason = self._arc_corrector(S0.x + d * tx0, S0.lam + d * tl0, tx0, tl0, d)
            self._fact_state = None
            if not ok:
                break
            N = self._converged_state(
                State(S0.step, lam, x, ev, self.path.loads(lam), iters, "limit", self._negative(), recs, arc=S0.arc + d)
            )
            fN = self._unit_tangent(N, ref)[1]
            best = N
            if abs(fN) < tol:
                break
            if fN > 0:
                d_lo, f_lo = d, fN
            else:
                d_hi, f_hi = d, fN
        if best is not None:
            lp.lam, lp.tau, lp.state = best.lam, best.arc, best
        return lp

    @staticmethod
    def _locate(a: State, b: State, c: State) -> LimitPoint:
        taus = (a.arc, b.arc, c.arc)
        coef = np.polyfit(np.asarray(taus), np.asarray([a.lam, b.lam, c.lam]), 2)
        if coef[0] < 0:
            tau = -coef[1] / (2 * coef[0])
            tau = min(max(tau, taus[0]), taus[2])
            lam = float(np.polyval(coef, tau))
        else:
            tau, lam = taus[1], b.lam
        return LimitPoint(lam=lam, tau=tau, states=(a, b, c), taus=taus)
