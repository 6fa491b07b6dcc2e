"""The verdict stage of a plan: the status and its evidence, from every start and end point.

:func:`judge` takes the solver's result and every start the planner has (the
multi-start's seeds, the static screen's postures for a task it flagged, the solver's own
end point) and returns a :class:`Verdict`:

* ``optimal``: the solver met its KKT conditions at a point meeting every constraint
  within the task's feasibility tolerance;
* ``infeasible``: a phase-1 solve (:func:`~fictload.planning.feasibility.phase1`) from
  *every* start converged with its least largest violation above the tolerance. The
  evidence is the smallest violation reached over all starts, its binding constraints and
  the number of starts. Still a local claim: each phase-1 explored the neighbourhood of
  its start, and a motion elsewhere is not ruled out;
* ``iteration_limit`` / ``error``: the solver hit its cap / broke down, and no phase-1
  classified the task; the message says whether a feasible motion is known.

A phase-1 that finds a feasible motion from any start rules ``infeasible`` out; if the
solver broke down (not at its cap), the verdict asks for a restart from that motion
(:attr:`Verdict.restart`). Phase-1 solves stop at the first start that finds a feasible
motion; each start is tried once per plan (:class:`Evidence`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..solvers.problem import SQPResult
from .feasibility import Phase1Result, phase1
from .transcription import Transcription


@dataclass(frozen=True, eq=False)
class Attempt:
    """One phase-1 solve of the verdict stage.

    Attributes:
        start: Name of the start it ran from (``end point``, ``screen``, a seed's name).
        result: Its outcome.
    """

    start: str
    result: Phase1Result


@dataclass(eq=False)
class Evidence:
    """The phase-1 solves of one plan so far (a start is never tried twice)."""

    attempts: list[Attempt] = field(default_factory=list)

    def tried(self, x: np.ndarray) -> bool:
        """Whether a phase-1 already ran from (numerically) this start."""
        return any(np.allclose(a.result.start_x, x, rtol=0.0, atol=1e-9)
                   for a in self.attempts if a.result.start_x is not None)

    def feasible(self) -> Attempt | None:
        """The first attempt that found a motion meeting every constraint."""
        return next((a for a in self.attempts if a.result.feasible), None)

    def best(self) -> Attempt | None:
        """The attempt with the smallest violation reached (converged ones first)."""
        if not self.attempts:
            return None
        return min(self.attempts, key=lambda a: (not a.result.converged, a.result.value))


@dataclass(frozen=True, eq=False)
class Verdict:
    """What :func:`judge` decided.

    Attributes:
        status: ``optimal`` | ``infeasible`` | ``iteration_limit`` | ``error``.
        message: Why, in one line.
        x: The point the plan reports: the solver's end point, or for ``infeasible`` the
            least violating phase-1 point (free vector, shape (n,)).
        certificate: The phase-1 behind the verdict (the best over all starts, with
            :attr:`Phase1Result.start` and :attr:`Phase1Result.starts` set), or None if
            none ran.
        attempts: Every phase-1 solve of the plan, in order.
        restart: A feasible motion to restart the solve from (free vector), or None.
    """

    status: str
    message: str
    x: np.ndarray
    certificate: Phase1Result | None = None
    attempts: tuple[Attempt, ...] = ()
    restart: np.ndarray | None = None


def search(transcription: Transcription, starts: Sequence[tuple[str, np.ndarray]],
           tolerance: float, evidence: Evidence,
           progress: Callable[[str], None] | None = None) -> Attempt | None:
    """Phase-1 from each start not tried yet, until one finds a feasible motion.

    Returns:
        That attempt, or None (every start's phase-1 stayed above ``tolerance``).
    """
    found = evidence.feasible()
    if found is not None:
        return found
    for name, x in starts:
        if evidence.tried(x):
            continue
        if progress:
            progress(f"verdict: phase-1 from {name}")
        attempt = Attempt(name, phase1(transcription, x, tolerance, progress=progress))
        evidence.attempts.append(attempt)
        if attempt.result.feasible:
            return attempt
    return None


def certified(evidence: Evidence) -> Verdict | None:
    """The ``infeasible`` verdict if every phase-1 so far converged above the tolerance
    (and at least one ran), else None."""
    if (not evidence.attempts or evidence.feasible() is not None
            or not all(a.result.converged for a in evidence.attempts)):
        return None
    best = evidence.best()
    certificate = dataclasses.replace(best.result, start=best.start,
                                      starts=len(evidence.attempts))
    return Verdict("infeasible", f"infeasible: {certificate.message()}", certificate.x,
                   certificate=certificate, attempts=tuple(evidence.attempts))


def judge(transcription: Transcription, solution: SQPResult, worst: float,
          starts: Sequence[tuple[str, np.ndarray]], tolerance: float, evidence: Evidence,
          restart: bool = True, progress: Callable[[str], None] | None = None) -> Verdict:
    """The plan's status from the solver's result and every start.

    Args:
        transcription: The task's transcription.
        solution: The solver's result.
        worst: Largest scaled violation at ``solution.x`` (every constraint kind).
        starts: The planner's starts, by name (free vectors); the solver's end point is
            tried first.
        tolerance: Largest violation that counts as met (scaled units).
        evidence: The plan's phase-1 solves so far; new ones are added to it.
        restart: Whether a breakdown may ask for a restart from a feasible motion.
        progress: Called with a line per phase-1.
    """
    def attempts() -> tuple[Attempt, ...]:
        return tuple(evidence.attempts)

    if worst <= tolerance:
        if solution.status == "optimal":
            return Verdict("optimal", solution.message, solution.x, attempts=attempts())
        status = "iteration_limit" if solution.status == "iteration_limit" else "error"
        return Verdict(status, f"{solution.message}; the last iterate meets every "
                       "constraint (not optimal)", solution.x, attempts=attempts())
    found = search(transcription, [("end point", solution.x), *starts], tolerance, evidence,
                   progress)
    infeasible = certified(evidence)
    if infeasible is not None:
        return infeasible
    best = evidence.best()
    count = len(evidence.attempts)
    status = "iteration_limit" if solution.status == "iteration_limit" else "error"
    if found is not None:
        if restart and status == "error":
            return Verdict(status, solution.message, solution.x, certificate=found.result,
                           attempts=attempts(), restart=found.result.x)
        note = (f"a feasible motion exists (phase-1 from {found.start}: "
                f"{found.result.message()})")
        certificate = found.result
    else:
        unconverged = sum(not a.result.converged for a in evidence.attempts)
        certificate = dataclasses.replace(best.result, start=best.start, starts=count)
        note = (f"{certificate.message()}; {unconverged} of {count} phase-1 solves did not "
                "converge, so no certificate")
    return Verdict(status, f"{solution.message}; stopped with violation {worst:.3g}, "
                   f"unclassified: {note}", solution.x, certificate=certificate,
                   attempts=attempts())
