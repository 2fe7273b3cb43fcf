"""The analysis plan: everything about a mechanism's analysis that its pose does not change.

Both executors of the batched analysis run one plan: the NumPy reference
(:mod:`spherikin.backends.reference`) and the compiled kernel
(:mod:`spherikin.backends.compiled`, which reads the plan's index tables). The plan fixes

* the single-dof (sub-)mechanisms: for a 1-dof mechanism the mechanism itself; for an
  n-dof one, one per input with every other input locked (Section 6 of the method);
* for each, the rigid bodies (links welded by locked joints), the order of the repeated
  Kennedy construction and the candidate circles of each secondary pole
  (:class:`~spherikin.kinematics.poles.KennedyPlan`), the six links i, f, o, k of the
  input-output relation (:class:`~spherikin.kinematics.singularity.RelationPoles`) and
  whether the pole relation applies at all;
* the loop, path, input and output tables of the rank truth.

The tolerances both executors use are those of :mod:`spherikin.tolerances`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ..kinematics.poles import KennedyPlan, mechanism_kennedy_plan
from ..kinematics.singularity import RelationPoles
from ..model import Mechanism


@dataclass(frozen=True, eq=False)
class SubPlan:
    """One single-dof (sub-)mechanism: joint `input` driven, the joints `locked` held.

    Attributes
    ----------
    input : str
    locked : tuple of str
    locked_indices : tuple of int
    classes : tuple of int
        The rigid body of each link (links joined by a locked joint are one body).
    kennedy : KennedyPlan
        Over the rigid bodies.
    relation : RelationPoles
        Input link i relative to f, output link o relative to k (link indices).
    same_reference : bool
        f and k are one body: the relation has three poles' triple, not two chains.
    applicable : bool
        The pole relation needs o, i, f distinct bodies, o != k, k != i and o != f; where
        it is False only the rank truth applies.
    """

    input: str
    locked: tuple[str, ...]
    locked_indices: tuple[int, ...]
    classes: tuple[int, ...]
    kennedy: KennedyPlan
    relation: RelationPoles
    same_reference: bool
    applicable: bool


@dataclass(frozen=True, eq=False)
class AnalysisPlan:
    """The pose-independent plan of a mechanism's singularity analysis.

    Built once per mechanism structure by :func:`analysis_plan`; hashable by identity.

    Attributes
    ----------
    inputs : tuple of str
    input_indices : tuple of int
    subs : tuple of SubPlan
        One per input (all other inputs locked); for a 1-dof mechanism the mechanism.
    whole : SubPlan
        The mechanism with nothing locked (its Kennedy plan gives the top-level poles).
    loop_matrix, path_matrix : ndarray
        Of the mechanism's :class:`~spherikin.model.Topology`.
    output_link, output_reference : int
        Link indices o and k.
    output_point : int or None
        Joint index of an output point (the pole method does not apply), else None.
    square : bool
        [C; E] is square (the spherical Gruebler count): the signed measures and the
        compiled kernel apply.
    """

    inputs: tuple[str, ...]
    input_indices: tuple[int, ...]
    subs: tuple[SubPlan, ...]
    whole: SubPlan
    loop_matrix: NDArray[np.float64]
    path_matrix: NDArray[np.float64]
    output_link: int
    output_reference: int
    output_point: int | None
    square: bool


def sub_plan(mech: Mechanism, input_joint: str, locked: tuple[str, ...]) -> SubPlan:
    """The plan of the single-dof mechanism driven by `input_joint`, `locked` held."""
    kennedy, classes = mechanism_kennedy_plan(mech, locked)
    rel = RelationPoles.of(mech, input_joint)
    cl = classes
    same = cl[rel.f] == cl[rel.k]
    applicable = (len({cl[rel.o], cl[rel.i], cl[rel.f]}) == 3 and cl[rel.o] != cl[rel.k]
                  and cl[rel.k] != cl[rel.i] and cl[rel.o] != cl[rel.f])
    return SubPlan(input_joint, locked, tuple(mech.joint_index[n] for n in locked), tuple(classes), kennedy, rel,
                   bool(same), bool(applicable))


def analysis_plan(mech: Mechanism) -> AnalysisPlan:
    """The analysis plan of a mechanism (built once per structure, shared by every pose).

    Returns
    -------
    AnalysisPlan

    Examples
    --------
    >>> from spherikin.spec import load_mechanism
    >>> plan = analysis_plan(load_mechanism("5r"))
    >>> [(s.input, s.locked) for s in plan.subs]
    [('A1', ('A2',)), ('A2', ('A1',))]
    >>> analysis_plan(load_mechanism("5r")) is plan
    True
    """
    return _plan_of(mech)


@lru_cache(maxsize=256)
def _plan_of(mech: Mechanism) -> AnalysisPlan:
    """The plan by the mechanism's value (one hash), shared through its skeleton."""
    return _build(_skeleton(mech))


def _skeleton(mech: Mechanism) -> Mechanism:
    """The mechanism without its pose, names and description: the key of its plan."""
    joints = tuple(replace(j, axis=(0.0, 0.0, 1.0), at=None) for j in mech.joints)
    return replace(mech, joints=joints, name="", description="")


@lru_cache(maxsize=256)
def _build(mech: Mechanism) -> AnalysisPlan:
    topo = mech.topology
    subs = tuple(sub_plan(mech, name, tuple(o for o in mech.inputs if o != name)) for name in mech.inputs)
    whole = subs[0] if len(subs) == 1 else sub_plan(mech, mech.inputs[0], ())
    li = mech.link_index
    point = None if mech.output.point is None else mech.joint_index[mech.output.point]
    return AnalysisPlan(
        inputs=mech.inputs,
        input_indices=mech.input_indices,
        subs=subs,
        whole=whole,
        loop_matrix=topo.loop_matrix,
        path_matrix=topo.path_matrix,
        output_link=li[mech.output.link],
        output_reference=li[mech.output.reference],
        output_point=point,
        square=3 * len(topo.chords) + len(mech.inputs) == len(mech.joints),
    )
