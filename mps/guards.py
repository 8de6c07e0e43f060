"""Divergence guards of the time loop: small objects the loop asks after every step.

Each guard's ``check(sim, step)`` returns None or raises :class:`Diverged`, whose message is the
whole one-line reason (the cause, the step, the time) that ``mps run`` prints and summary.json keeps.
The order of :func:`default_guards` is the order of the checks within a step.  The particles leaving
the tank (or their positions turning non-finite) are found by the backend inside the step, at its
neighbour-list rebuild; :func:`during_step` words that error like the others.
"""
from __future__ import annotations

import math

import numpy as np

from . import config as C
from .backends.base import DivergenceError

PPE_STALL_STEPS = 10  # consecutive unconverged PPE solves that stop a run
CHECK_EVERY = 10  # steps between the speed and kinetic-energy checks
SPEED_LIMIT = 10.0  # fluid speeds above SPEED_LIMIT * u_ref (Config.velocity_scale) stop a run


class Diverged(DivergenceError):
    """A guard stopped the run; the message is complete (cause, step, time)."""


def power_bound(cfg: C.Config, mass: float) -> float:
    """P_ref = M (g + A omega^2) u_ref [W]: an upper bound on how fast the liquid can gain kinetic energy.

    The liquid gains kinetic energy from gravity (at most M g |mean w| <= M g u_ref) and from the
    wall's work (at most |F| |v_tank| with |F| <= M (g + A omega^2) and |v_tank| <= A omega <= u_ref);
    u_ref = sqrt(2 g h) + A omega (Config.velocity_scale).  A rise of kinetic energy faster than
    mps.energy_jump * P_ref over CHECK_EVERY steps is energy out of nothing: a blow-up.  Measured on
    the 2D and 3D runs of BENCHMARKS.md the largest legitimate rise is under 5 % of this bound."""
    return mass * (cfg.fluid.g + cfg.tank_accel_bound) * cfg.velocity_scale  # A omega^2 for a sine


def during_step(err: DivergenceError, step: int, t: float) -> Diverged:
    """The backend's own divergence test (non-finite positions, particles far outside the tank) failed
    inside step ``step``, which started at time ``t``."""
    return Diverged(f"{err} at step {step}, t = {t:.6g} s: the run diverged")


class Guard:
    """One divergence test, asked after every completed step (``step`` is mps.outputs.Step)."""

    def check(self, sim, step) -> None:
        raise NotImplementedError


class FiniteForce(Guard):
    """The tank force must stay finite (checked before it is written anywhere)."""

    def check(self, sim, step):
        if not np.all(np.isfinite(step.force)):
            raise Diverged(f"non-finite force at step {step.number}, t = {step.t:.6g} s: the run diverged")


class PpeStall(Guard):
    """The PPE solve ending at its iteration limit above its tolerance ``PPE_STALL_STEPS`` steps in a row."""

    def __init__(self, maxiter: int, rtol: float, steps: int = PPE_STALL_STEPS):
        self.maxiter, self.rtol, self.steps = maxiter, rtol, steps
        self.stalled = 0  # consecutive unconverged solves so far

    def check(self, sim, step):
        iters, res = step.info.ppe_iters, step.info.ppe_residual
        if iters >= self.maxiter and not res <= self.rtol:
            self.stalled += 1
            if self.stalled >= self.steps:
                raise Diverged(
                    f"PPE not converged in {self.maxiter} iterations (residual {res:.3g} > "
                    f"mps.ppe_rtol = {self.rtol:g}) for {self.stalled} consecutive steps, at step "
                    f"{step.number}, t = {step.t:.6g} s: the run diverged or mps.ppe_maxiter is too small")
        else:
            self.stalled = 0


class SpeedLimit(Guard):
    """Every ``every`` steps: the fastest fluid particle must not exceed ``limit`` [m/s] (SPEED_LIMIT u_ref)."""

    def __init__(self, limit: float, every: int = CHECK_EVERY):
        self.limit, self.every = limit, every

    def check(self, sim, step):
        if step.number % self.every:
            return
        vmax = sim.backend.max_fluid_speed(sim.state)
        if not vmax <= self.limit:
            raise Diverged(f"fluid speed {vmax:.3g} m/s above {self.limit:.3g} m/s ({SPEED_LIMIT:g} u_ref) at step "
                           f"{step.number}, t = {step.t:.6g} s: the run diverged")


class EnergyJump(Guard):
    """Every ``every`` steps: the liquid's kinetic energy [J, whole tank] must not have risen faster than
    ``max_power`` = mps.energy_jump * P_ref [W] since the previous check (see :func:`power_bound`)."""

    def __init__(self, max_power: float, every: int = CHECK_EVERY):
        self.max_power, self.every = max_power, every
        self.last = None  # (t, kinetic energy) at the previous check

    def check(self, sim, step):
        if step.number % self.every:
            return
        ke_now = sim.backend.kinetic_energy(sim.state) * sim.scale
        if self.last is not None:
            t0, ke0 = self.last
            rise, span = ke_now - ke0, step.t - t0
            if not rise <= self.max_power * span:
                raise Diverged(
                    f"kinetic energy jumped from {ke0:.4g} J to {ke_now:.4g} J in {span:.3g} s "
                    f"(rise {rise / span:.4g} W > mps.energy_jump * P_ref = {self.max_power:.4g} W) "
                    f"at step {step.number}, t = {step.t:.6g} s: the run diverged")
        self.last = (step.t, ke_now)


def default_guards(sim) -> list[Guard]:
    """The guards of an MPS run, fresh (no history), in the order they are checked."""
    cfg = sim.cfg
    guards = [FiniteForce(), PpeStall(sim.prm.ppe_maxiter, sim.prm.ppe_rtol),
              SpeedLimit(SPEED_LIMIT * cfg.velocity_scale)]
    if cfg.mps.energy_jump > 0:
        guards.append(EnergyJump(cfg.mps.energy_jump * power_bound(cfg, sim.liquid_mass)))
    return guards
