"""Poses on one assembly branch, for batches of input vectors and for single ones.

Where the closed form applies (:func:`spherikin.position.dyad_plan`), the poses are
those of one closed-form assembly mode (``branch``: its index, default the mode of the
file's pose) from :mod:`spherikin.backends.compiled`: a mode is a sign pattern of the
dyads, and a fold of a dyad is where it meets another mode, so a branch never changes
within a sweep. Otherwise the poses are those that
:func:`spherikin.position.solve_inputs_batch` reaches from the file's pose (``branch``
0).

Input values are offsets from the file's pose, in radians.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..backends import compiled
from ..errors import InputError
from ..model import Mechanism
from ..position import solve_inputs_batch, solve_pose

FloatArray = NDArray[np.float64]


class Poser:
    """Poses of a mechanism on one assembly branch, for batches and single inputs.

    Parameters
    ----------
    mech : Mechanism
    branch : int, optional
        Closed-form mode index (default: the mode of the file's pose). Only 0 (the
        file's branch, reached by continuation) where the closed form does not apply.

    Attributes
    ----------
    mech : Mechanism
    closed : bool
        Whether poses come from the closed form.
    branch : int
        The branch's index.
    signs : tuple of float
        The dyad signs of the closed-form mode (empty without the closed form).

    Raises
    ------
    InputError
        (argument ``"branch"``) for a branch that does not exist.
    """

    def __init__(self, mech: Mechanism, branch: int | None = None) -> None:
        self.mech = mech
        signs = compiled.mode_signs(mech)
        self.closed = signs is not None
        if signs is not None:
            if branch is None:
                fm = compiled.file_mode(mech)
                branch = 0 if fm is None else fm
            if not 0 <= branch < len(signs):
                raise InputError(f"expected a mode from 0 to {len(signs) - 1}, got {branch}", "branch")
            self.signs = signs[branch]
        else:
            if branch not in (None, 0):
                raise InputError("this mechanism has no closed form; only branch 0 (the file's) exists", "branch")
            branch = 0
            self.signs = ()
        self.branch = int(branch)

    def describe(self) -> str:
        """How the poses are found, in words (for the Dataset's attributes)."""
        if self.closed:
            return f"closed-form assembly mode {self.branch} (dyad signs {list(self.signs)})"
        return "reached by continuation from the file's pose"

    def poses(self, values: FloatArray) -> tuple[FloatArray, FloatArray | None]:
        """Poses for a batch of input vectors.

        Parameters
        ----------
        values : ndarray, shape (..., n_inputs)
            Input offsets from the file's pose, radians, in ``mech.inputs`` order.

        Returns
        -------
        axes : ndarray, shape (..., J, 3)
            Unit joint axes; NaN where not assembled.
        discriminants : ndarray, shape (..., n_dyads), or None
            The dyad discriminants where the closed form applies (negative: that dyad
            does not close), else None.
        """
        values = np.asarray(values, dtype=float)
        if self.closed:
            return compiled.closed_form_poses(self.mech, values, self.branch)
        sol = solve_inputs_batch(self.mech, {n: values[..., i] for i, n in enumerate(self.mech.inputs)})
        axes = np.where(sol.success[..., None, None], sol.axes, np.nan)
        return axes, None

    def pose(self, values: FloatArray) -> FloatArray | None:
        """The pose for one input vector.

        Parameters
        ----------
        values : ndarray, shape (n_inputs,)
            Input offsets, radians.

        Returns
        -------
        ndarray, shape (J, 3), or None
            None where not assembled.
        """
        values = np.asarray(values, dtype=float)
        if self.closed:
            axes = self.poses(values)[0]
            return None if not np.all(np.isfinite(axes)) else axes
        sol = solve_pose(self.mech, {n: float(values[i]) for i, n in enumerate(self.mech.inputs)})
        return sol.axes if sol.success else None

    def discriminants(self, values: FloatArray) -> FloatArray:
        """The dyad discriminants for one input vector (closed form only).

        Parameters
        ----------
        values : ndarray, shape (n_inputs,)
            Input offsets, radians.

        Returns
        -------
        ndarray, shape (n_dyads,)
        """
        disc = self.poses(np.asarray(values, dtype=float))[1]
        assert disc is not None
        return disc


__all__ = ["Poser"]
