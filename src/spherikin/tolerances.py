"""The named tolerances of the analysis, in one place.

Every executor of the analysis (the NumPy reference and the compiled kernel of
:mod:`spherikin.backends`) and every single-pose function reads these; none writes its own
literal. All are dimensionless: axes and poles are unit vectors, so a sine, a singular
value or a determinant of unit columns compares directly with them.
"""

from __future__ import annotations

#: Default tolerance of the singularity conditions: a measure (8a..9b, 1a..3, rank_I,
#: rank_II) at or below it holds.
TOL = 1e-9
#: Singular values at or below this count as zero in rank decisions (instantaneous dof,
#: idle motions, undetermined poles).
RANK_TOL = 1e-9
#: Sine between two Kennedy great circles (or between the two poles that fix one) below
#: which the construction of a secondary pole leaves it undetermined.
KENNEDY_TOL = 1e-10
#: The three poles of a Kennedy triple coincide (no great circle through them) where the
#: largest cross product of two of them is at or below this.
TRIPLE_TOL = 1e-14
#: Which antipode is on the positive shell is decided by the first coordinate of x, y, z
#: whose magnitude exceeds this.
SHELL_ATOL = 1e-12
#: The compiled kernel hands a pose to the NumPy reference where the smallest singular
#: value of [C; e_in] (or of [C; E]) is at or below this: near a jump of the instantaneous
#: dof, where the reference's rank decisions matter.
CERTIFY = 1e-6
#: Located singular poses: Brent's absolute tolerance on the input angle (radians).
LOCATE_XTOL = 1e-14
#: Inputs within this (radians) of a branch point of the loop equations (located to
#: about 1e-15 rad by the bordered system of :mod:`spherikin.position.branch`) are at it:
#: the pose there is the branch point's, and only inputs farther on are beyond it.
BRANCH_TOL = 1e-12
#: Inputs within this (radians, relative to max(1, |input|): the rounding of an input) of a
#: located dead centre (a fold, where the pose moves like the square root of the distance,
#: so no wider window would keep it to 1e-8 rad) are at it.
FOLD_TOL = 1e-15
#: A dyad's discriminant whose local minimum is at or below this touches zero there (a
#: double root: a change point, where two assembly modes meet without a dead centre);
#: the atol of :func:`spherikin.geometry.circle_intersection`.
DOUBLE_ROOT_TOL = 1e-12
#: The conditions listed at a located singular pose are those whose measure is below this.
CONDITION_TOL = 1e-6
