"""What a sweep or a map computes: the swept inputs' grids, the held inputs, the checks.

A :class:`SweepSpec` holds one (sweep) or two (map) :class:`Axis` in degrees, the other
inputs' held offsets (degrees), the tolerance and the branch; it is stored in the
Dataset (attribute ``spec``) and compared on resuming. The computation works in
radians: :func:`input_vectors` gives the input vectors of the grid, :func:`row_chunks`
cuts it into chunks of rows of the first swept input.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..checks import check_tol
from ..errors import InputError
from ..model import Mechanism
from ..spec import mechanism_as_dict
from ..tolerances import TOL

FloatArray = NDArray[np.float64]

#: Most samples of a sweep or map (100 million): the file is written chunk by chunk, so
#: the bound is the disk and the time (hundreds of bytes a sample; hours at numeric
#: mechanisms' speed), checked before anything is allocated.
MAX_SAMPLES = 100_000_000
#: Most samples of one row of a map (one value of its first input): a chunk holds whole
#: rows, so a row is in memory at once.
MAX_ROW_SAMPLES = 1_000_000


@dataclass(frozen=True)
class Axis:
    """One swept input: its name and start, stop, step in degrees (stop included).

    Attributes
    ----------
    name : str
        The input joint (or, for a design sweep, the parameter).
    start, stop, step : float
        Degrees; ``start <= stop``, ``step > 0``.
    """

    name: str
    start: float
    stop: float
    step: float

    @property
    def size(self) -> int:
        """The number of samples."""
        return max(math.floor((self.stop - self.start) / self.step + 1e-9) + 1, 1)

    @property
    def degrees(self) -> FloatArray:
        """The samples, shape (n,), degrees: ``start + k step`` up to ``stop``."""
        return self.degrees_of(slice(None))

    @property
    def radians(self) -> FloatArray:
        """The samples, shape (n,), radians."""
        return np.asarray(np.radians(self.degrees), dtype=float)

    def degrees_of(self, rows: slice) -> FloatArray:
        """The samples ``degrees[rows]``, computed alone (equal to them bit for bit)."""
        return np.asarray(self.start + self.step * np.arange(*rows.indices(self.size)), dtype=float)


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep or map computes (stored in the file, checked on resuming).

    Attributes
    ----------
    axes : tuple of Axis
        One (sweep) or two (map) swept inputs.
    held : dict[str, float]
        The other inputs' offsets, degrees (0 where not given).
    tol : float
        Tolerance of the singularity conditions.
    branch : int or None
        Closed-form assembly mode (None: the file's), see
        :class:`~spherikin.sweeps.poser.Poser`.
    points : tuple of (str, (float, float, float))
        Points fixed to links whose paths on the sphere are stored (variables
        ``point_1``, ``point_2``, ...): the link and the point at the file's pose, frame
        coordinates (unit vectors).
    """

    axes: tuple[Axis, ...]
    held: dict[str, float] = field(default_factory=dict)
    tol: float = TOL
    branch: int | None = None
    points: tuple[tuple[str, tuple[float, float, float]], ...] = ()

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid's shape: the number of samples of each swept input."""
        return tuple(a.size for a in self.axes)

    def as_json(self, mech: Mechanism) -> str:
        """The mechanism and the arguments as canonical JSON (the Dataset's ``spec``)."""
        data: dict[str, object] = {
            "mechanism": mechanism_as_dict(mech),
            "axes": [[a.name, a.start, a.stop, a.step] for a in self.axes],
            "held": {k: float(v) for k, v in sorted(self.held.items())},
            "tol": self.tol,
            "branch": self.branch,
        }
        if self.points:
            data["points"] = [[link, list(p)] for link, p in self.points]
        return json.dumps(data, sort_keys=True)


def spec_from_ranges(ranges: Mapping[str, tuple[float, float, float]], held: Mapping[str, float] | None = None,
                     tol: float = TOL, branch: int | None = None,
                     points: Sequence[tuple[str, Sequence[float]]] = ()) -> SweepSpec:
    """A SweepSpec from ``{name: (start, stop, step)}`` in degrees.

    Parameters
    ----------
    ranges : mapping of str to (float, float, float)
        The swept inputs (one or two), degrees.
    held : mapping of str to float, optional
        Offsets of other inputs, degrees.
    tol : float
    branch : int, optional
    points : sequence of (str, 3-vector)
        Points fixed to links to trace: (link, point at the file's pose); scaled to unit
        length.

    Returns
    -------
    SweepSpec

    Raises
    ------
    InputError
        For a point that is not a finite, non-zero 3-vector.
    """
    return SweepSpec(tuple(Axis(n, *map(float, r)) for n, r in ranges.items()),
                     {k: float(v) for k, v in (held or {}).items()}, float(tol), branch,
                     tuple((str(link), _unit_point(link, p)) for link, p in points))


def _unit_point(link: str, p: Sequence[float]) -> tuple[float, float, float]:
    v = np.asarray(p, dtype=float).ravel()
    n = float(np.linalg.norm(v)) if v.shape == (3,) and np.all(np.isfinite(v)) else 0.0
    if n < 1e-12:
        raise InputError(f"expected a finite, non-zero 3-vector, got {list(v)}", "trace_point", key=str(link))
    u = v / n
    return (float(u[0]), float(u[1]), float(u[2]))


def check_spec(mech: Mechanism, spec: SweepSpec) -> None:
    """Check a SweepSpec against a mechanism.

    Raises
    ------
    InputError
        A tolerance that is not a positive number (``"tol"``); not one or two swept
        inputs, an input swept twice or both swept and held; a
        name that is not an input (argument ``"ranges"`` or ``"held"``, key the name);
        a range that is not ``start <= stop`` with ``step > 0`` (``"ranges"``).
    """
    check_tol(spec.tol)
    names = [a.name for a in spec.axes]
    if not 1 <= len(names) <= 2:
        raise InputError(f"expected one or two swept inputs, got {len(names)}")
    for argument, given in (("ranges", names), ("held", list(spec.held))):
        for n in given:
            if n not in mech.inputs:
                raise InputError(f"not an input joint; inputs are {', '.join(mech.inputs)}", argument, key=n)
    if len(set(names)) != len(names):
        raise InputError("an input is swept twice")
    if set(names) & set(spec.held):
        raise InputError(f"input {min(set(names) & set(spec.held))!r} is both swept and held")
    for link, _ in spec.points:
        if link not in mech.link_index:
            raise InputError(f"no such link; links are {', '.join(mech.links)}", "trace_point", key=link)
    for a in spec.axes:
        if not (math.isfinite(a.start) and math.isfinite(a.stop) and math.isfinite(a.step)) or a.step <= 0 \
                or a.stop < a.start:
            raise InputError(f"expected START <= STOP and STEP > 0, got {a.start}:{a.stop}:{a.step}", "ranges",
                             key=a.name)
    check_size(mech, spec)


def bytes_per_sample(mech: Mechanism, spec: SweepSpec) -> int:
    """About how many bytes a sample takes in the file (its float64 variables: the ratios,
    measures, angles of every joint, transmission angles, signed measures, points)."""
    return 8 * (12 + 2 * len(mech.joints) + len(mech.inputs) + len(spec.axes) + 3 * len(spec.points))


def _bytes(n: float) -> str:
    for unit in ("bytes", "kB", "MB", "GB", "TB", "PB", "EB"):
        if n < 1000 or unit == "EB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1000
    raise AssertionError  # pragma: no cover


def check_size(mech: Mechanism, spec: SweepSpec) -> None:
    """Refuse, before anything is allocated, a grid of more than :data:`MAX_SAMPLES`
    samples or a map row of more than :data:`MAX_ROW_SAMPLES`, saying its size.

    Raises
    ------
    InputError
        (argument ``"ranges"``)
    """
    sizes = [math.floor((a.stop - a.start) / a.step + 1e-9) + 1 for a in spec.axes]  # exact, no float product
    total = math.prod(sizes)
    shape = " x ".join(f"{n:,}" for n in sizes)
    if total > MAX_SAMPLES:
        raise InputError(f"the grid has {total:,} samples ({shape}), about {_bytes(total * bytes_per_sample(mech, spec))} "
                         f"on disk; a sweep or map has at most {MAX_SAMPLES:,}: take a larger STEP or a smaller range",
                         "ranges")
    if len(sizes) > 1 and math.prod(sizes[1:]) > MAX_ROW_SAMPLES:
        raise InputError(f"a row of the map has {math.prod(sizes[1:]):,} samples (of {spec.axes[1].name}); a row has "
                         f"at most {MAX_ROW_SAMPLES:,} (it is computed at once): take a larger STEP for it", "ranges",
                         key=spec.axes[1].name)


def input_vectors(mech: Mechanism, spec: SweepSpec, rows: slice | None = None) -> FloatArray:
    """The input vectors of the grid.

    Parameters
    ----------
    mech : Mechanism
    spec : SweepSpec
    rows : slice, optional
        Rows of the first swept input (default all).

    Returns
    -------
    ndarray, shape (n_0, [n_1,] n_inputs)
        Radians, in ``mech.inputs`` order; held inputs at their offsets.
    """
    first = np.radians(spec.axes[0].degrees_of(rows if rows is not None else slice(None)))
    grids = [first, *(a.radians for a in spec.axes[1:])]
    mesh = np.meshgrid(*grids, indexing="ij")
    shape = mesh[0].shape
    out = np.zeros((*shape, len(mech.inputs)))
    for i, name in enumerate(mech.inputs):
        if name in spec.held:
            out[..., i] = math.radians(spec.held[name])
    for a, m in zip(spec.axes, mesh):
        out[..., mech.inputs.index(a.name)] = m
    return out


def row_chunks(spec: SweepSpec, chunk_points: int) -> list[slice]:
    """Cut the grid into chunks of whole rows of the first swept input.

    Parameters
    ----------
    spec : SweepSpec
    chunk_points : int
        Samples per chunk (at least one row).

    Returns
    -------
    list of slice
        Rows of the first swept input, in order, covering the grid.
    """
    n0 = spec.shape[0]
    per_row = int(np.prod(spec.shape[1:])) if len(spec.axes) > 1 else 1
    rows = max(1, chunk_points // max(per_row, 1))
    return [slice(s, min(n0, s + rows)) for s in range(0, n0, rows)]


__all__ = ["MAX_ROW_SAMPLES", "MAX_SAMPLES", "Axis", "SweepSpec", "bytes_per_sample", "check_size", "check_spec",
           "input_vectors", "row_chunks", "spec_from_ranges"]
