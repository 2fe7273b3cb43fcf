"""Batched sweeps and singularity maps over the input space, exact singular poses.

:func:`run` computes a sweep (one swept input) or a map (two): poses from the position
analysis on one assembly branch, the batched analysis of every sample
(:func:`spherikin.backends.analyze_poses`), the exact location of every singularity
crossed and, in 2-D, the singularity curves, as an :class:`xarray.Dataset`. It runs in
chunks, reports progress, can be interrupted (what was computed is kept) and resumed.

Modules
-------
* :mod:`~spherikin.sweeps.measures`: the signed measures whose sign changes bracket the
  singularities (:func:`type_i_crossing`, :func:`signed_measures`);
* :mod:`~spherikin.sweeps.poser`: :class:`Poser`, poses on one assembly branch (the
  closed form, or continuation from the file's pose);
* :mod:`~spherikin.sweeps.grid`: :class:`Axis`, :class:`SweepSpec`,
  :func:`spec_from_ranges`, the grid's input vectors and chunks, the checks;
* :mod:`~spherikin.sweeps.locate`: the singular poses of a 1-D sweep by Brent's method
  (:func:`locate_1d`, :class:`SingularPose`);
* :mod:`~spherikin.sweeps.curves`: the curves of a map by continuation
  (:func:`trace_curve`, :func:`trace_curves`);
* :mod:`~spherikin.sweeps.dataset`: the Dataset below (:func:`empty_dataset`), NetCDF
  in and out (:func:`write_dataset`, :func:`open_dataset`), :func:`summarize`;
* :mod:`~spherikin.sweeps.runner`: the one resumable chunked run with checkpoints,
  shared with :mod:`spherikin.designs` (:class:`ResumeError`);
* :mod:`~spherikin.sweeps.compute`: :func:`compute_chunk` and :func:`run`.

Input values are offsets from the file's pose (radians in the API, degrees in the
Dataset's coordinates), as in ``spherikin analyze --input``.

The Dataset (read by the figure code; keep these names)
-------------------------------------------------------
* dims: the swept inputs (``A`` or ``A1``, ``A2``), coordinates in degrees (units "deg");
* ``ratio`` (NaN where undefined), ``type`` (int8: 0 none, 1 I, 2 II, 3 III, -1 not
  assembled), ``assembled`` (bool), ``branch`` (int), ``measure_<cond>`` per condition
  (1-dof 8a, 8b, 9a, 9b; n-dof 1a, 1b, 2, 3; and rank_I, rank_II), n-dof also
  ``ratio_<input>``, ``paper_type`` and ``computed`` (false: not computed yet);
* dim ``singular`` (sweeps): ``singular_<input>`` (deg, every input), ``singular_type``
  (str), ``singular_conditions`` (str, comma-separated, the conditions whose measure is
  below 1e-6 at the located pose);
* dim ``curve_point`` (maps): ``curve_id`` (int), ``curve_<input>`` (deg, the swept
  inputs), ``curve_type`` (str): the traced curves as polylines;
* attributes: ``kind``, ``spec`` (the mechanism and arguments, checked on resuming),
  ``complete`` (0 while interrupted), ``branch_method``, ``curve_method``.

Where [C; E] is not square (a mechanism without the spherical Gruebler count) the signed
measures do not exist: the samples are analysed, nothing is located or traced.
"""

from ..backends import analyze_poses, measure_names
from ..kinematics.velocity import is_square, output_velocities, submotions, type_ii_measure
from .compute import compute_chunk, run
from .curves import trace_curve, trace_curves
from .dataset import empty_dataset, open_dataset, summarize, write_dataset
from .grid import Axis, SweepSpec, spec_from_ranges
from .locate import SingularPose, locate_1d
from .measures import signed_measures, type_i_crossing
from .poser import Poser
from .runner import ResumeError

__all__ = [
    "Axis",
    "Poser",
    "ResumeError",
    "SingularPose",
    "SweepSpec",
    "analyze_poses",
    "compute_chunk",
    "empty_dataset",
    "is_square",
    "locate_1d",
    "measure_names",
    "open_dataset",
    "output_velocities",
    "run",
    "signed_measures",
    "spec_from_ranges",
    "submotions",
    "summarize",
    "trace_curve",
    "trace_curves",
    "type_i_crossing",
    "type_ii_measure",
    "write_dataset",
]
