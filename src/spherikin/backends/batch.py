"""The batched singularity analysis of arrays of poses, and the one place a backend is chosen.

Two executors run the same analysis: the NumPy reference (:mod:`spherikin.kinematics`) and
the compiled kernel (:mod:`spherikin.backends.compiled`, numba). :func:`use_compiled`
decides which runs; poses the compiled kernel cannot certify are recomputed by the
reference, so results equal it to rounding.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..checks import check_arguments, check_poses
from ..errors import InputError
from ..kinematics.singularity import CONDITIONS_1DOF, STATEMENTS_NDOF, rank_measures, type_code
from ..kinematics.velocity import output_velocities, type_ii_measure
from ..model import Mechanism
from ..tolerances import TOL
from . import compiled
from .plan import analysis_plan
from .reference import MultiArrays, SubArrays, multi_dof_kernel, single_dof_kernel

FloatArray = NDArray[np.float64]

#: Poses analysed together (bounds the memory of the batched kernels).
ANALYSIS_CHUNK = 32768
#: Type code of a sample that does not assemble.
NOT_ASSEMBLED = -1
ENGINES = ("auto", "compiled", "numpy")


def use_compiled(mech: Mechanism, n_poses: int, engine: str = "auto") -> bool:
    """Whether the compiled kernel analyses `n_poses` poses of `mech`: the one decision.

    ``engine="numpy"`` never, ``"compiled"`` wherever it applies (numba installed, an
    output link, the spherical Gruebler count), ``"auto"`` for batches of at least
    ``compiled.MIN_BATCH`` poses where it applies.

    Raises
    ------
    InputError
        For an unknown engine.
    """
    if engine not in ENGINES:
        raise InputError(f"expected 'auto', 'compiled' or 'numpy', got {engine!r}", "engine")
    if engine == "numpy" or not compiled.available(mech):
        return False
    return engine == "compiled" or n_poses >= compiled.MIN_BATCH


def measure_names(mech: Mechanism) -> tuple[str, ...]:
    """The ``measure_<cond>`` variables of a mechanism's sweeps.

    Returns
    -------
    tuple of str
        1-dof: 8a, 8b, 9a, 9b, rank_I, rank_II; n-dof: 1a, 1b, 2, 3, rank_I, rank_II;
        a point output: rank_I, rank_II.
    """
    if mech.output.point is not None:
        return ("rank_I", "rank_II")
    if len(mech.inputs) == 1:
        return (*CONDITIONS_1DOF, "rank_I", "rank_II")
    return (*STATEMENTS_NDOF, "rank_I", "rank_II")


def _kernel(mech: Mechanism, axes: FloatArray, tol: float) -> dict[str, FloatArray]:
    """The reference analysis of assembled poses (N, J, 3) as the Dataset's variables (N,)."""
    out: dict[str, NDArray[Any]] = {}
    plan = analysis_plan(mech)
    if plan.output_point is not None:
        rank_i, rank_ii = rank_measures(mech, axes, mech.inputs, (), tol)
        code = type_code(rank_i <= tol, rank_ii <= tol)
        out.update(ratio=np.full(len(axes), np.nan), type=code, paper_type=np.full(len(axes), -1, np.int8),
                   measure_rank_I=rank_i, measure_rank_II=rank_ii)
        return out
    k: SubArrays | MultiArrays
    if len(mech.inputs) == 1:
        k = single_dof_kernel(mech, axes, sub=plan.subs[0], tol=tol)
        out["ratio"] = k.ratio
        for name in CONDITIONS_1DOF:
            out[f"measure_{name}"] = k.measures[name]
        out["paper_type"] = k.paper_type if plan.subs[0].applicable else np.full(len(axes), -1, np.int8)
    else:
        k = multi_dof_kernel(mech, axes, tol)
        out["ratio"] = np.full(len(axes), np.nan)
        for name in STATEMENTS_NDOF:
            out[f"measure_{name}"] = k.measures[name]
        for name, sub in zip(mech.inputs, k.subs):
            out[f"ratio_{name}"] = sub.ratio
        out["paper_type"] = k.paper_type
    out["measure_rank_I"] = k.rank_I
    out["measure_rank_II"] = k.rank_II
    out["type"] = k.type
    return out


def analyze_poses(
    mech: Mechanism, axes: FloatArray, tol: float = TOL, chunk: int = ANALYSIS_CHUNK, *,
    engine: str = "auto", signed: bool = False,
) -> dict[str, NDArray[Any]]:
    """The batched singularity analysis of an array of poses.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (..., J, 3)
        Joint axes; a pose with a NaN component counts as not assembled.
    tol : float
        Tolerance of the singularity conditions (dimensionless measures).
    chunk : int
        Poses the NumPy reference analyses together (it bounds the memory of its
        temporaries; the compiled kernel writes every pose's results in place, with
        none).
    engine : {"auto", "compiled", "numpy"}
        ``"compiled"``: the compiled kernel of :mod:`spherikin.backends.compiled` (results equal
        the NumPy kernels' to rounding; poses it cannot certify are recomputed by them);
        ``"numpy"``: the reference executor :mod:`spherikin.backends.reference`; ``"auto"``:
        compiled for batches of at least ``compiled.MIN_BATCH`` poses where it applies
        (:func:`use_compiled` decides).
    signed : bool
        Also return ``W`` (..., 3, n) and ``f_II`` (...) of
        :func:`~spherikin.kinematics.velocity.output_velocities` and
        :func:`~spherikin.kinematics.velocity.type_ii_measure` (the data of the sign tests).

    Returns
    -------
    dict of ndarray, each of shape (...)
        The Dataset's variables by name (the layout of :mod:`spherikin.sweeps`):
        ``ratio`` (1-dof: output rate / input rate, NaN where undefined or for n-dof),
        ``ratio_<input>`` (n-dof: the ratio of each single-input sub-mechanism),
        ``measure_<cond>`` for each of :func:`measure_names`, ``type`` and ``paper_type``
        (int8: 0 none, 1 I, 2 II, 3 III, -1 not assembled; ``paper_type`` is also -1
        where the pole method does not apply) and ``assembled`` (bool).

    Raises
    ------
    InputError
        For an unknown engine.

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> mech = load_mechanism("four-bar")
    >>> out = analyze_poses(mech, mech.axes[None])
    >>> out["type"].shape, int(out["type"][0])
    ((1,), 0)
    """
    axes = check_poses(check_arguments(mech, tol), axes)  # the public boundary: (..., J, 3), a positive tol
    batch = axes.shape[:-2]
    flat = axes.reshape(-1, *axes.shape[-2:])
    n_in = len(mech.inputs)
    # at most len(flat) poses assemble: where that many do not make the compiled kernel
    # run, the assembled ones do not either
    if use_compiled(mech, len(flat), engine):
        done = _analyze_compiled(mech, flat, tol, chunk, engine, signed)
        if done is not None:
            return {k: v.reshape(*batch, *v.shape[1:]) for k, v in done.items()}
    ok = np.all(np.isfinite(flat), axis=(-1, -2))
    names = ["ratio", *(f"ratio_{n}" for n in mech.inputs if len(mech.inputs) > 1),
             *(f"measure_{m}" for m in measure_names(mech))]
    if mech.output.point is not None:
        names = ["ratio", *(f"measure_{m}" for m in measure_names(mech))]
    result: dict[str, NDArray[Any]] = {n: np.full(flat.shape[0], np.nan) for n in names}
    result["type"] = np.full(flat.shape[0], NOT_ASSEMBLED, dtype=np.int8)
    result["paper_type"] = np.full(flat.shape[0], NOT_ASSEMBLED, dtype=np.int8)
    w_all = np.full((flat.shape[0], 3, n_in), np.nan) if signed else None
    f2_all = np.full(flat.shape[0], np.nan) if signed else None
    idx = np.nonzero(ok)[0]
    _reference_into(mech, flat, idx, tol, chunk, result, w_all, f2_all)
    result["assembled"] = ok
    out = {k: v.reshape(batch) for k, v in result.items()}
    if signed:
        out["W"] = w_all.reshape(*batch, 3, n_in)  # type: ignore[union-attr]
        out["f_II"] = f2_all.reshape(batch)  # type: ignore[union-attr]
    return out


def _reference_into(mech: Mechanism, flat: FloatArray, idx: NDArray[np.intp], tol: float, chunk: int,
                    result: dict[str, NDArray[Any]], w_all: FloatArray | None, f2_all: FloatArray | None) -> None:
    """The reference analysis of poses flat[idx], `chunk` at a time, into the arrays of
    `result` (and W, f_II where given)."""
    step = max(1, chunk)
    for start in range(0, len(idx), step):
        part = idx[start:start + step]
        with np.errstate(invalid="ignore", divide="ignore"):
            k = _kernel(mech, flat[part], tol)
            for name, value in k.items():
                result[name][part] = value
            if w_all is not None:
                w_all[part] = output_velocities(mech, flat[part])
            if f2_all is not None:
                f2_all[part] = type_ii_measure(mech, flat[part])


def _analyze_compiled(mech: Mechanism, flat: FloatArray, tol: float, chunk: int, engine: str,
                      signed: bool) -> dict[str, NDArray[Any]] | None:
    """analyze_poses by the compiled kernel, which writes the variables in place (poses
    that do not assemble included: NaN and -1); the poses it does not certify are
    recomputed by the reference. None where `engine` is "auto" and fewer than
    ``compiled.MIN_BATCH`` poses assemble (the reference then runs alone)."""
    vals, codes, w, cert, ok = compiled.run_kernel(mech, flat, tol, want_w=signed)
    if engine == "auto" and not use_compiled(mech, int(np.count_nonzero(ok)), engine):
        return None
    result = compiled.result_dict(mech, vals, codes)
    f2 = vals[compiled.ROW_F_II]
    rest = np.flatnonzero(~cert)
    if len(rest):
        _reference_into(mech, flat, rest, tol, chunk, result, w if signed else None, f2 if signed else None)
    result["assembled"] = ok
    if signed:
        result["W"] = w
        result["f_II"] = f2
    return result


def pose_velocities(mech: Mechanism, axes: FloatArray, tol: float = TOL) -> FloatArray:
    """:func:`~spherikin.kinematics.velocity.output_velocities` of one pose (J, 3), by the
    compiled kernel where it applies.

    Returns
    -------
    ndarray, shape (3, n)
    """
    if use_compiled(mech, 1, "compiled"):
        _k, w, _f2, ok = compiled.analysis_kernel(mech, axes[None], tol)
        if ok[0]:
            return w[0]
    return output_velocities(mech, axes)
