"""The typed results of the position analysis, its error, and the wording of its failures.

Every solver of :mod:`spherikin.position` returns one of these frozen dataclasses; the
messages that say why an input was not reached are built here, once, together with
their *cause* (the same words without the requested input's own value), so that a
caller can group failures without parsing the message.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import AssemblyError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class DeadCentre:
    """An input dead centre located on a straight input path.

    There the loop equations with the inputs locked lose rank (type II): the solution
    curve turns back, and inputs beyond it cannot be reached on this branch.

    Attributes
    ----------
    values : dict[str, float]
        Every input's value at the dead centre, radians from the file's pose.
    axes : ndarray, shape (J, 3)
        The pose at the dead centre.
    sigma_min : float
        Smallest singular value of the loop equations with the inputs locked there
        (chord rates eliminated); zero at an exact dead centre.
    kind : {"fold", "branch point"}
        ``"fold"``: the path turns back there (the usual dead centre). ``"branch
        point"``: the rank is lost where branches cross (e.g. two axes of a dyad
        coincide); the path could go on, but the branch beyond is not determined, so it
        stops there too.
    """

    values: dict[str, float]
    axes: FloatArray
    sigma_min: float
    kind: str = "fold"

    def describe(self) -> str:
        """``A = 172.345 deg`` (every input that moves), for messages."""
        return describe_values(self.values)


@dataclass(frozen=True)
class PoseSolution:
    """The result of one position solve (:func:`~spherikin.position.solve_pose`).

    Attributes
    ----------
    axes : ndarray, shape (J, 3)
        The pose reached: the requested one where `success`; otherwise the last pose
        reached on the path (the dead centre, where one stopped it).
    success : bool
    residual : float
        Loop closure error of `axes`: the largest |R_a a_k - R_b a_k| over the chords.
    iterations : int
        Newton iterations spent, all steps together.
    reason : str
        Empty on success; otherwise why, naming the input, its value and the cause.
    values : dict[str, float]
        The requested inputs, radians from the file's pose (every input, 0 where not given).
    reached : dict[str, float]
        The inputs at `axes`.
    joint_angles : ndarray, shape (J,)
        Every joint's angle at `axes` relative to the file's pose, radians (tree joints
        continuous along the path; chord joints in (-pi, pi]).
    steps : int
        Accepted continuation steps.
    dead_centre : DeadCentre or None
        The input dead centre that stopped the path, if any; on success, the dead centre
        or branch point the target is at (within :data:`~spherikin.tolerances.FOLD_TOL` or
        :data:`~spherikin.tolerances.BRANCH_TOL`).
    method : str
        ``"continuation"``, ``"continuation, closed form"`` (the branch found by
        continuation, the pose then taken from the closed form), ``"continuation, at a
        dead centre"`` or ``"continuation, at a branch point"`` (the target is at one: the
        pose is the one located there).
    cause : str
        Empty on success; otherwise `reason` without the requested input values (e.g.
        ``beyond the dead centre at 172.3 deg reached from the file's pose (...)``): the
        same for every target stopped by the same dead centre.
    """

    axes: FloatArray
    success: bool
    residual: float
    iterations: int
    reason: str
    values: dict[str, float]
    reached: dict[str, float]
    joint_angles: FloatArray
    steps: int = 0
    dead_centre: DeadCentre | None = None
    method: str = "continuation"
    cause: str = ""
    tangent: FloatArray | None = field(default=None, repr=False, compare=False)
    """Unit tangent (free tree angles, then inputs) of the path at `axes` (internal use)."""


@dataclass(frozen=True)
class BatchSolution:
    """Poses for arrays of inputs (:func:`~spherikin.position.solve_inputs_batch`).

    Attributes
    ----------
    axes : ndarray, shape (..., J, 3)
        NaN where not reached.
    success : ndarray of bool, shape (...)
    residual : ndarray, shape (...)
        Loop closure error; NaN where not reached.
    joint_angles : ndarray, shape (..., J)
        Radians from the file's pose: the given values for the inputs, every other
        joint's relative rotation in (-pi, pi]; NaN where not reached.
    """

    axes: FloatArray
    success: NDArray[np.bool_]
    residual: FloatArray
    joint_angles: FloatArray


@dataclass(frozen=True)
class PathResult:
    """A traced path of inputs (:func:`~spherikin.position.trace_path`).

    Attributes
    ----------
    values : dict[str, ndarray]
        Every input along the path, shape (n,) each, radians from the file's pose.
    axes : ndarray, shape (n, J, 3)
        The pose at each step; NaN where the step was not reached.
    reached : ndarray of bool, shape (n,)
    residual : ndarray, shape (n,)
    joint_angles : ndarray, shape (n, J)
        Radians from the file's pose, continuous along the path (chord joints unwrapped).
    reasons : tuple of str
        Per step: empty where reached, otherwise why not (naming the step's inputs).
    dead_centres : tuple of DeadCentre
        Every distinct dead centre that stopped a step, in the order met.
    dead_centre_steps : tuple of int
        For each dead centre, the first step it stopped.
    causes : tuple of (str or None)
        Per step: None where reached, otherwise the reason without the step's own input
        values (:attr:`PoseSolution.cause`), so that the failed steps group by cause
        (every step stopped by one dead centre has the same cause).
    """

    values: dict[str, FloatArray]
    axes: FloatArray
    reached: NDArray[np.bool_]
    residual: FloatArray
    joint_angles: FloatArray
    reasons: tuple[str, ...]
    dead_centres: tuple[DeadCentre, ...]
    dead_centre_steps: tuple[int, ...]
    causes: tuple[str | None, ...] = ()

    @property
    def dead_centre(self) -> DeadCentre | None:
        """The first dead centre met, or None."""
        return self.dead_centres[0] if self.dead_centres else None

    def __len__(self) -> int:
        return int(self.reached.shape[0])


@dataclass(frozen=True)
class AssemblyModes:
    """Every assembly mode for given inputs (:func:`~spherikin.position.find_assembly_modes`).

    Attributes
    ----------
    axes : ndarray, shape (m, J, 3)
        The distinct poses, nearest to the file's pose first.
    residual : ndarray, shape (m,)
    method : str
        ``"closed form"`` (exact: every mode) or ``"multi-start"`` (numeric search).
    values : dict[str, float]
        The inputs, radians from the file's pose.
    branch : int or None
        Index of the mode continuous with the file's pose along the straight input path,
        or None where that path is stopped by a dead centre (or it was not asked for).
    starts : int
        Numeric starts tried (0 for the closed form).
    branch_reason : str
        Why `branch` is None, where it was asked for.
    """

    axes: FloatArray
    residual: FloatArray
    method: str
    values: dict[str, float]
    branch: int | None = None
    starts: int = 0
    branch_reason: str = ""

    def __len__(self) -> int:
        return int(self.axes.shape[0])

    def unreachable(self, name: str = "") -> UnreachableInputError | None:
        """Where no mode exists, the error that says so; None where there are modes.

        Parameters
        ----------
        name : str
            The mechanism's name, for the message.

        Returns
        -------
        UnreachableInputError or None
            Naming the first input that moves from the file's pose (or the first input).
        """
        if len(self):
            return None
        moving = [k for k, v in self.values.items() if v != 0.0] or list(self.values)
        where = ", ".join(f"{k} = {math.degrees(v):.9g} deg" for k, v in self.values.items())
        return UnreachableInputError(
            moving[0], self.values[moving[0]],
            f"{name or 'the mechanism'} cannot be assembled at {where}: no assembly mode exists ({self.method})",
            self.values,
        )


@dataclass(frozen=True)
class ClosedFormModes:
    """Every closed-form assembly mode over a batch of inputs
    (:func:`~spherikin.position.closed_form_modes`).

    Attributes
    ----------
    axes : ndarray, shape (..., M, J, 3)
        Mode k has dyad signs ``signs[k]``; NaN where it does not assemble.
    valid : ndarray of bool, shape (..., M)
    discriminants : ndarray, shape (..., M, n_dyads)
        Of each dyad's circle intersection: 0 at a dyad's fold (input dead centre).
    signs : ndarray, shape (M, n_dyads)
        +1 / -1: the side of the great circle through a dyad's known axes p, q on which
        its middle axis m lies (sign of det[p, q, m]); the label of the branch.
    file_mode : int or None
        The mode of the file's pose (its signs), None where the file's pose is at a fold.
    """

    axes: FloatArray
    valid: NDArray[np.bool_]
    discriminants: FloatArray
    signs: FloatArray
    file_mode: int | None


class UnreachableInputError(AssemblyError):
    """The requested inputs cannot be reached on the branch of the file's pose.

    Parameters
    ----------
    input : str
        The (first) input joint that moves.
    value : float
        Its requested value, radians.
    reason : str
        Why, e.g. ``input A = 190 deg is beyond the dead centre at 172.3 deg reached
        from the file's pose (...)``; also the error's message.
    values : dict[str, float]
        Every requested input, radians.
    dead_centre : DeadCentre or None
    cause : str
        `reason` without the requested input values (``beyond the dead centre at ...``);
        `reason` itself where it names no requested value.

    Each parameter is kept as the attribute of the same name.
    """

    def __init__(self, input: str, value: float, reason: str, values: dict[str, float] | None = None,
                 dead_centre: DeadCentre | None = None, cause: str | None = None) -> None:
        self.input = input
        self.value = value
        self.values = dict(values or {input: value})
        self.reason = reason
        self.dead_centre = dead_centre
        self.cause = reason if cause is None else cause
        super().__init__(reason)

    def __reduce__(self) -> tuple[type[UnreachableInputError], tuple[object, ...]]:
        # pickled (e.g. from a worker process) it keeps its fields
        return (type(self), (self.input, self.value, self.reason, self.values, self.dead_centre, self.cause))


# ---------------------------------------------------------------------- wording
def fmt_deg(x: float) -> str:
    """Radians as degrees with 9 significant digits."""
    return f"{math.degrees(x):.9g}"


def describe_values(values: Mapping[str, float], only_moving: bool = False) -> str:
    """``A = 30 deg, B = 0 deg`` (only the non-zero ones where `only_moving`)."""
    items = [(k, v) for k, v in values.items() if not only_moving or v != 0.0]
    return ", ".join(f"{k} = {fmt_deg(v)} deg" for k, v in items)


def beyond_message(values: Mapping[str, float], dead: DeadCentre | None, start: Mapping[str, float],
                   at_start: bool) -> tuple[str, str]:
    """Why `values` are not reached from `start`: the message and its cause.

    Parameters
    ----------
    values : mapping of str to float
        The requested inputs, radians (every input).
    dead : DeadCentre or None
        What stopped the straight path from `start` to `values`.
    start : mapping of str to float
        The inputs where the path started, radians (every input).
    at_start : bool
        Whether the path is stopped where it starts.

    Returns
    -------
    reason : str
        ``input A = 190 deg is beyond the dead centre at 172.3 deg ...``.
    cause : str
        The same without the requested values: ``beyond the dead centre at ...``.
    """
    if dead is None:
        return "not reached", "not reached"
    moving = {k: v for k, v in values.items() if v != start[k]} or dict(values)
    where = "reached from the file's pose" if not any(start.values()) else "reached from " + describe_values(start)
    if at_start:
        where = "where the path starts"
    what = "the dead centre" if dead.kind == "fold" else "a branch point"
    why = "the loop equations with the inputs locked lose rank there"
    if dead.kind != "fold":
        why += " and branches cross: the branch beyond it is not determined"
    if len(moving) == 1:
        (name, value), = moving.items()
        cause = f"beyond {what} at {fmt_deg(dead.values[name])} deg {where} ({why})"
        return f"input {name} = {fmt_deg(value)} deg is {cause}", cause
    dead_moving = {k: dead.values[k] for k in moving}
    cause = f"beyond {what} at {describe_values(dead_moving)} on the straight input path {where} ({why})"
    return f"inputs {describe_values(moving)} are {cause}", cause
