"""Shared pieces of the bending scenarios: parameter blocks, excitations,
tracking metrics and output helpers. Units: SI (or the normalised beam
a_b = 1 m^4/s^2, L = 1 m, in which lengths are in units of L)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ..config.base import Length, StrictModel
from .bending_observer import BendingDPO
from .bending_plant import hermite_beam, modal_beam
from .plotting import plot_profile_snapshots, plot_time_histories


class BeamSpec(StrictModel):
    """Plant: ``a_b = EI/m`` (m^4/s^2), ``b_b = eta EI/m`` (m^4/s), length ``L``;
    ``plant = "modal"`` (``n`` clamped-free modes, scheme (70)) or ``"hermite"``
    (``n`` cubic Hermite elements)."""

    L: Length = 1.0
    a_b: float = Field(1.0, gt=0)
    b_b: float = Field(0.01, gt=0)
    plant: Literal["modal", "hermite"] = "modal"
    n: int = Field(12, ge=2, le=200)

    def make(self, input: str):
        """The plant model for ``input`` (``"root_slope"`` or ``"tip_force"``)."""
        build = modal_beam if self.plant == "modal" else hermite_beam
        return build(self.n, self.L, self.a_b, self.b_b, input)


class ObserverSpec(StrictModel):
    """DPO (51)-(54): ``n_modes`` observer modes, adaptation rate ``gamma_a``,
    ``delta`` of (54), bound ``W_bound`` (m/s^2) on the uniform-load estimate."""

    n_modes: int = Field(8, ge=2, le=100)
    gamma_a: float = Field(1.0e4, gt=0)
    delta: float = Field(1.0, ge=0)
    W_bound: float = Field(10.0, gt=0)
    projection: Literal["smooth", "box"] = "smooth"

    def make(self, beam: BeamSpec, p: float, input: str) -> BendingDPO:
        """The observer for gain ``p`` (m^-4) on ``beam``."""
        return BendingDPO(beam.L, beam.a_b, beam.b_b, p, self.n_modes, input, gamma_a=self.gamma_a,
                          delta=self.delta, W_bound=self.W_bound, projection=self.projection)


def sinusoid_exo(R0: float, omega: float, load: float = 0.0, pulse=None):
    """``exo(t) = [R, R', F, P]`` for ``R = R0 sin(omega t)`` (m, rad/s), a
    constant uniform load ``F`` (m/s^2) and an optional tip pulse ``P(t)`` (m^2/s^2)."""
    def exo(t):
        return np.array([R0 * np.sin(omega * t), R0 * omega * np.cos(omega * t), load,
                         pulse(t) if pulse is not None else 0.0])
    return exo


def half_sine_pulse(t0: float, width: float, impulse: float):
    """Tip force per unit mass ``P(t)`` (m^2/s^2): a half sine on
    ``[t0, t0 + width]`` with time integral ``impulse`` (m^2/s)."""
    amp = impulse * np.pi / (2.0 * width)

    def pulse(t):
        return amp * np.sin(np.pi * (t - t0) / width) if t0 <= t <= t0 + width else 0.0
    return pulse


def sinusoid_fit(t, y, omega):
    """Least-squares ``y ~ A sin(omega t - phi) + c``; returns ``(A, phi_deg, c)``
    (``phi > 0``: ``y`` lags ``sin(omega t)``)."""
    M = np.column_stack([np.sin(omega * t), np.cos(omega * t), np.ones_like(t)])
    (s, c, off), *_ = np.linalg.lstsq(M, y, rcond=None)
    return float(np.hypot(s, c)), float(-np.degrees(np.arctan2(c, s))), float(off)


def tracking_metrics(res: dict, R0: float, omega: float, t_ss: float, t_end: float) -> dict:
    """rms of ``y - R`` relative to ``R0`` over the whole run and over
    ``t >= t_ss`` (steady window), and the sinusoid fit of ``y`` there
    (amplitude ratio, phase lag in degrees, offset in m)."""
    t, e = res["t"], res["y"] - res["R"]
    out = {"completed": bool(not res["diverged"] and t[-1] >= t_end - 1e-9), "t_last_s": float(t[-1]),
           "rms_error_over_R0_full": float(np.sqrt(np.mean(e**2)) / R0)}
    ss = t >= t_ss
    if out["completed"] and np.count_nonzero(ss) > 10:
        A, phi, off = sinusoid_fit(t[ss], res["y"][ss], omega)
        out.update({"rms_error_over_R0_steady": float(np.sqrt(np.mean(e[ss] ** 2)) / R0),
                    "max_abs_error_over_R0_steady": float(np.max(np.abs(e[ss])) / R0),
                    "amplitude_ratio": A / R0, "phase_lag_deg": phi, "offset_m": off})
    else:
        out.update({"rms_error_over_R0_steady": None, "max_abs_error_over_R0_steady": None,
                    "amplitude_ratio": None, "phase_lag_deg": None, "offset_m": None})
    return out


def envelope_decay_rate(t, x) -> float | None:
    """Exponential decay rate (1/s, positive = decaying) of the envelope of an
    oscillating signal ``x(t)``: least-squares slope of ``log|x|`` at its local
    maxima (None with fewer than three maxima)."""
    a = np.abs(np.asarray(x, dtype=float))
    k = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
    k = k[a[k] > 0]
    if k.size < 3:
        return None
    slope = np.polyfit(np.asarray(t)[k], np.log(a[k]), 1)[0]
    return float(-slope)


def clist(z) -> list:
    """Complex numbers as ``[[re, im], ...]`` (JSON)."""
    return [[float(np.real(v)), float(np.imag(v))] for v in np.atleast_1d(z)]


def pad(t_full, t, v):
    """``v(t)`` on the grid ``t_full`` with NaN after the run stopped."""
    out = np.full(len(t_full), np.nan)
    out[: len(v)] = v
    return out


def write_run_plots(folder, name: str, title: str, res: dict, profiles, y_grid, u_label: str):
    """Time histories (tip vs reference, error, input) and profile snapshots
    for one controller: ``plots/<name>_time.png``, ``plots/<name>_profiles.png``."""
    t = res["t"]
    plot_time_histories(t, {"tip xi(L) (m)": {"reference R": res["R"], "output y": res["y"]},
                            "error y - R (m)": res["y"] - res["R"], u_label: res["u"]},
                        folder.plots / f"{name}_time.png", title=title)
    plot_profile_snapshots(y_grid, t, profiles, folder.plots / f"{name}_profiles.png", n_snapshots=14,
                           ylabel="deflection xi (m)", xlabel="span y (m)", title=title)
