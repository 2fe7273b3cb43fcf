"""Figures of spherical mechanisms in the paper's style, maps, and the interactive report.

Needs the plotting extra (``pip install 'spherikin[plot]'``: matplotlib, plotly); nothing
here is imported by ``import spherikin``. Static figures use matplotlib's Agg canvas.

* :func:`sphere_figure` - the mechanism on the reference sphere (links as great-circle
  arcs, labelled poles, optional Kennedy great circles, a singularity badge);
* :func:`plane_figure` - the same on the reference plane x = 1 (the paper's Figs. 2-3);
* :func:`map_figure`, :func:`sweep_figure` - from the Dataset of ``spherikin map`` and
  ``spherikin sweep``; :func:`dataset_figure` also draws a Dataset of ``spherikin design``;
* :func:`write_report` - one self-contained HTML page (plotly, inlined).

Examples
--------
>>> from spherikin.spec import load_mechanism
>>> fig = sphere_figure(load_mechanism("four-bar"))
>>> fig.savefig("four-bar.png")  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..model import Mechanism

__all__ = [
    "VIEWS",
    "check_view",
    "dataset_figure",
    "map_figure",
    "plane_figure",
    "sphere_figure",
    "sweep_figure",
    "write_dataset_figure",
    "write_figure",
    "write_report",
]

#: The views of :func:`write_figure`.
VIEWS = ("sphere", "plane")


def _scene(mech: Mechanism, axes: Any = None, inputs: dict[str, float] | None = None,  # type: ignore[no-untyped-def]
           submechanism: str | None = None):
    from dataclasses import replace

    from .scene import build_scene

    axes = None if axes is None else np.asarray(axes, dtype=float)
    if submechanism is None:
        return build_scene(mech, axes, inputs=inputs)
    from ..errors import InputError

    if submechanism not in mech.inputs or len(mech.inputs) < 2:
        raise InputError(f"expected an input of a mechanism with several inputs (inputs: {', '.join(mech.inputs)})",
                         "submechanism", value=submechanism)
    scene = build_scene(mech, axes, inputs=inputs, submechanism=submechanism)
    locked = ", ".join(o for o in mech.inputs if o != submechanism)
    return replace(scene, title=f"{scene.title}: {submechanism} driven, {locked} locked")


def sphere_figure(mech: Mechanism, axes: Any = None, kennedy: bool = False,
                  inputs: dict[str, float] | None = None, submechanism: str | None = None) -> Figure:
    """The sphere view of a mechanism at a pose.

    Parameters
    ----------
    mech : Mechanism
    axes : array_like, shape (J, 3), optional
        The pose; the file's by default.
    kennedy : bool
        Draw the Kennedy great circles through the poles.
    inputs : dict of str to float, optional
        Input turns from the file's pose (degrees), for the title.
    submechanism : str, optional
        For an n-dof mechanism: draw the single-dof sub-mechanism driven by this input (the
        others locked; Section 6), with its poles and its singularity.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from .sphere_view import draw_sphere_view

    return draw_sphere_view(_scene(mech, axes, inputs, submechanism), kennedy=kennedy)


def plane_figure(mech: Mechanism, axes: Any = None, kennedy: bool = False,
                 inputs: dict[str, float] | None = None, submechanism: str | None = None) -> Figure:
    """The reference-plane view (x = 1) of a mechanism at a pose.

    Parameters and Returns as :func:`sphere_figure`.
    """
    from .plane_view import draw_plane_view

    return draw_plane_view(_scene(mech, axes, inputs, submechanism), kennedy=kennedy)


def write_figure(mech: Mechanism, out: str | Path, view: str = "sphere", axes: Any = None,
                 kennedy: bool = False, inputs: dict[str, float] | None = None,
                 submechanism: str | None = None) -> Path:
    """Draw a view of a mechanism and write it; the format (PNG, SVG, PDF) is the suffix's.

    Parameters
    ----------
    mech : Mechanism
    out : str or Path
        The file to write (.png, .svg or .pdf).
    view : str
        One of :data:`VIEWS`: "sphere" (:func:`sphere_figure`) or "plane"
        (:func:`plane_figure`).
    axes, kennedy, inputs, submechanism
        As :func:`sphere_figure`.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For an unknown view (``argument`` "view"), file suffix or directory (``argument`` "out").
    """
    from ._mpl import check_format, save

    check_view(view)
    check_format(out)
    maker = sphere_figure if view == "sphere" else plane_figure
    return save(maker(mech, axes, kennedy=kennedy, inputs=inputs, submechanism=submechanism), out)


def check_view(view: str) -> str:
    """Check the name of a view: one of :data:`VIEWS`.

    Raises
    ------
    InputError
        ``argument`` "view", for another name.
    """
    from ..errors import InputError

    if view not in VIEWS:
        raise InputError(f"expected one of {', '.join(VIEWS)}", "view", value=view)
    return view


def write_dataset_figure(dataset: Any, out: str | Path, measure: str | None = None, view: str | None = None) -> Path:
    """Draw the map (2-D) or sweep (1-D) figure of a Dataset and write it (PNG, SVG, PDF by suffix).

    Parameters
    ----------
    dataset : xarray.Dataset or str or Path
        A Dataset of ``spherikin sweep`` / ``map``, or its NetCDF file.
    out : str or Path
        The file to write (.png, .svg or .pdf).
    measure : str, optional
        The condition whose measure shades a map (default: the smallest).
    view : {None, "coupler"}
        ``"coupler"``: the coupler curves of a sweep that followed points
        (:func:`spherikin.plot.coupler.coupler_figure`) instead of the sweep figure.

    Returns
    -------
    Path

    Raises
    ------
    InputError
        For an unknown suffix or directory (``argument`` "out"), a missing or unreadable
        file (``argument`` "data") or an unknown measure (``argument`` "measure").
    """
    from ._io import load_data
    from ._mpl import check_format, save

    check_format(out)
    if isinstance(dataset, (str, Path)):
        dataset = load_data(dataset)
    if view == "coupler":
        from .coupler import coupler_figure

        return save(coupler_figure(dataset), out)
    from .workspace_view import is_workspace, workspace_figure

    if is_workspace(dataset):  # spherikin workspace: polar tilt-and-torsion maps and the sphere view
        return save(workspace_figure(dataset, measure=measure), out)
    return save(dataset_figure(dataset, measure=measure), out)


def map_figure(dataset: Any, measure: str | None = None) -> Figure:
    """2-D map figure of a Dataset written by ``spherikin map``.

    See :func:`spherikin.plot.maps.map_figure`.
    """
    from .maps import map_figure as _map_figure

    return _map_figure(dataset, measure=measure)


def dataset_figure(dataset: Any, measure: str | None = None) -> Figure:
    """Map (2-D) or sweep (1-D) figure of a Dataset, by its number of input dimensions; the
    panels of a design Dataset (:func:`spherikin.plot.design_view.design_figure`)."""
    from .maps import dataset_figure as _dataset_figure

    return _dataset_figure(dataset, measure=measure)


def sweep_figure(dataset: Any) -> Figure:
    """1-D sweep figure (ratio and measures). See :func:`spherikin.plot.maps.sweep_figure`."""
    from .maps import sweep_figure as _sweep_figure

    return _sweep_figure(dataset)


def write_report(mech: Mechanism, out: str | Path, **kwargs: Any) -> Path:
    """Write the self-contained interactive HTML report. See :func:`spherikin.plot.report.write_report`."""
    from .report import write_report as _write_report

    return _write_report(mech, out, **kwargs)
