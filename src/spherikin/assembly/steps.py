"""The constructive steps of the assembly, on a problem (structure, dimensions, shapes) and a pose.

See :mod:`spherikin.assembly` for the order of the steps and the definitions.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SpecError
from ..geometry import circle_intersection, orthonormal_frame, swing
from .shapes import ARC_TOL_DEG, PARALLEL, cross3, link_shape

FloatArray = NDArray[np.float64]

#: Guessed joint angles of the seeds: this many for the first guessed joint, then fewer.
SEED_ANGLES = (24, 12, 6)

AXES = np.eye(3)


def _deg(x: float) -> str:
    return f"{math.degrees(x):.6g}"


def _unit(v: FloatArray) -> FloatArray:
    return np.asarray(v / np.linalg.norm(v), dtype=float)


def _det(a: FloatArray, b: FloatArray, c: FloatArray) -> float:
    return float(np.dot(cross3(a, b), c))


def arc_between(p: FloatArray, q: FloatArray) -> float:
    return math.atan2(float(np.linalg.norm(cross3(p, q))), float(np.dot(p, q)))


def _parallel(p: FloatArray, q: FloatArray) -> bool:
    return bool(np.linalg.norm(cross3(p, q)) <= PARALLEL)


def _fit(si: FloatArray, sj: FloatArray, pi: FloatArray, pj: FloatArray) -> FloatArray:
    """The rotation taking si to pi and the great circle si-sj to the one pi-pj (sj's side)."""
    return np.asarray(orthonormal_frame(pi, pj) @ orthonormal_frame(si, sj).T, dtype=float)


def _turn(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation taking unit a to unit b (a half turn about a normal where opposite)."""
    axis = cross3(a, b)
    s, c = float(np.linalg.norm(axis)), float(np.dot(a, b))
    if s <= PARALLEL:
        if c > 0:
            return np.eye(3)
        axis = cross3(a, AXES[int(np.argmin(np.abs(a)))])
        s = 0.0
    return rotation(_unit(axis) * math.atan2(s, c))


def rotation(w: FloatArray) -> FloatArray:
    """Rodrigues: the rotation by |w| about w."""
    t = float(np.linalg.norm(w))
    if t < 1e-300:
        return np.eye(3)
    k = w / t
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.asarray(np.eye(3) + math.sin(t) * kx + (1.0 - math.cos(t)) * (kx @ kx), dtype=float)


def angle_about(u: FloatArray, r0: FloatArray, r1: FloatArray) -> float:
    """The angle at u from the arc u-r0 to the arc u-r1, right-handed about u, in (-pi, pi]."""
    t0, t1 = r0 - np.dot(r0, u) * u, r1 - np.dot(r1, u) * u
    a = math.atan2(float(np.dot(cross3(t0, t1), u)), float(np.dot(t0, t1)))
    return math.pi if a == -math.pi else a


def wrap(a: float) -> float:
    return math.pi - (math.pi - a) % (2 * math.pi)


# ---------------------------------------------------------------------- the problem
class Problem:
    """The structure and the dimensions, checked and in radians, with each link's shape."""

    def __init__(self, frame: str, links: Sequence[str], joints: Sequence[tuple[str, str, tuple[str, str]]],
                 inputs: Sequence[str], dims: Mapping[str, Any]) -> None:
        self.frame = frame
        self.links = tuple(links)
        self.names = tuple(j[0] for j in joints)
        self.types = tuple(j[1] for j in joints)
        self.jlinks = tuple(j[2] for j in joints)
        self.index = {n: k for k, n in enumerate(self.names)}
        self.carried: dict[str, list[int]] = {name: [] for name in self.links}
        for k, (a, b) in enumerate(self.jlinks):
            self.carried[a].append(k)
            self.carried[b].append(k)
        self.inputs = tuple(self.index[n] for n in inputs)
        arcs = self._arcs(dims.get("arcs") or {})
        self.angles = self._angles(dims.get("angles") or {})
        self.branches = self._branches(dims.get("branches") or {})
        self.guesses = self._guesses(dims.get("guesses") or {})
        sides = self._sides(dims.get("sides") or {})
        self.placement = self._placement(dims.get("placement") or {})
        self.shape: dict[str, dict[int, FloatArray]] = {}
        for link in self.links:
            self.shape[link] = link_shape(link, self.carried[link], arcs.get(link, {}), self.names,
                                          sides.get(link, 1), f"dimensions.arcs.{link}")

    # -- checks of the dimensions against the structure
    def _joint_list(self, link: str) -> str:
        return ", ".join(self.names[j] for j in self.carried[link])

    def _pair(self, link: str, key: Any) -> tuple[int, int]:
        where = f"dimensions.arcs.{link}.{key}"
        on = {self.names[j]: j for j in self.carried[link]}
        text = str(key).strip()
        found = []
        for k, ch in enumerate(text):
            if ch == "-":
                a, b = text[:k].strip(), text[k + 1:].strip()
                if a in on and b in on:
                    found.append((a, b))
        if len(found) > 1:
            raise SpecError(f"{text!r} can be read as {' or '.join(repr(f'{a}-{b}') for a, b in found)}; "
                            "rename the joints so that their names hold no '-'", where)
        if not found:
            if "-" not in text:
                raise SpecError(f"expected two joints of link {link!r} joined by '-' (e.g. "
                                f"'{self.names[self.carried[link][0]]}-...'); its joints are {self._joint_list(link)}",
                                where)
            for k, ch in enumerate(text):
                if ch == "-":
                    for name in (text[:k].strip(), text[k + 1:].strip()):
                        if name not in on:
                            what = ("is a joint, but not one of link" if name in self.index
                                    else "is not a joint of the mechanism, nor of link")
                            raise SpecError(f"{name!r} {what} {link!r}; its joints are {self._joint_list(link)}", where)
        a, b = found[0]
        if a == b:
            raise SpecError(f"an arc joins two different joints, got {a!r} twice", where)
        return on[a], on[b]

    def _arcs(self, given: Mapping[str, Mapping[Any, float]]) -> dict[str, dict[tuple[int, int], float]]:
        out: dict[str, dict[tuple[int, int], float]] = {}
        for link, pairs in given.items():
            if link not in self.carried:
                raise SpecError(f"unknown link {link!r}; links are {list(self.links)}", f"dimensions.arcs.{link}")
            if len(self.carried[link]) < 2:
                raise SpecError(f"link {link!r} carries one joint ({self._joint_list(link)}): it has no arcs",
                                f"dimensions.arcs.{link}")
            mine: dict[tuple[int, int], float] = {}
            keys: dict[tuple[int, int], Any] = {}
            for key, deg in pairs.items():
                i, j = self._pair(link, key)
                pair = (min(i, j), max(i, j))
                if pair in mine:
                    raise SpecError(f"the arc {self.names[pair[0]]}-{self.names[pair[1]]} is given twice (also "
                                    f"{keys[pair]!r})", f"dimensions.arcs.{link}.{key}")
                mine[pair], keys[pair] = math.radians(deg), key
            out[link] = mine
        for link in self.links:
            if len(self.carried[link]) >= 2 and link not in out:
                raise SpecError(f"no arcs for link {link!r} (joints {self._joint_list(link)}); give the arc between "
                                "each pair of its joints, e.g. "
                                f"'{self.names[self.carried[link][0]]}-{self.names[self.carried[link][1]]}'",
                                "dimensions.arcs")
        return out

    def _angles(self, given: Mapping[str, float]) -> dict[int, float]:
        out: dict[int, float] = {}
        for name, deg in given.items():
            where = f"dimensions.angles.{name}"
            if name not in self.index:
                raise SpecError(f"unknown joint {name!r}; joints are {list(self.names)}", where)
            if self.index[name] not in self.inputs:
                raise SpecError(f"joint {name!r} is not an input; angles are given for the inputs "
                                f"({', '.join(self.names[j] for j in self.inputs)})", where)
            out[self.index[name]] = math.radians(deg)
        missing = [self.names[j] for j in self.inputs if j not in out]
        if missing:
            raise SpecError(f"missing the absolute angle (degrees) of input {', '.join(map(repr, missing))}",
                            "dimensions.angles")
        return out

    def _branches(self, given: Mapping[str, int]) -> dict[int, int]:
        for name in given:
            if name not in self.index:
                raise SpecError(f"unknown joint {name!r}; joints are {list(self.names)}", f"dimensions.branches.{name}")
        return {self.index[n]: int(s) for n, s in given.items()}

    def _guesses(self, given: Mapping[str, float]) -> dict[int, float]:
        for name in given:
            if name not in self.index:
                raise SpecError(f"unknown joint {name!r}; joints are {list(self.names)}", f"dimensions.guesses.{name}")
        return {self.index[n]: math.radians(v) for n, v in given.items()}

    def _sides(self, given: Mapping[str, Any]) -> dict[str, Any]:
        for link, side in given.items():
            where = f"dimensions.sides.{link}"
            if link not in self.carried:
                raise SpecError(f"unknown link {link!r}; links are {list(self.links)}", where)
            k = len(self.carried[link])
            if k < 3:
                raise SpecError(f"link {link!r} carries {k} joint(s): sides are for links of three joints or more",
                                where)
            if isinstance(side, list) and len(side) != k - 2:
                rest = [self.names[j] for j in self.carried[link][2:]]
                raise SpecError(f"expected {k - 2} sign(s), one for each joint of link {link!r} from its third on "
                                f"({', '.join(rest)}), got {len(side)}", where)
        return dict(given)

    def _placement(self, given: Mapping[str, Sequence[float]]) -> list[tuple[int, FloatArray]]:
        out = []
        if len(given) > 2:
            raise SpecError(f"expected one or two joints of the frame, got {len(given)}", "dimensions.placement")
        for name, v in given.items():
            where = f"dimensions.placement.{name}"
            if name not in self.index:
                raise SpecError(f"unknown joint {name!r}; joints are {list(self.names)}", where)
            if self.index[name] not in self.carried[self.frame]:
                raise SpecError(f"joint {name!r} is not on the frame {self.frame!r}; the placement puts frame joints "
                                f"({self._joint_list(self.frame)})", where)
            out.append((self.index[name], _unit(np.asarray(v, dtype=float))))
        if len(out) == 2 and _parallel(out[0][1], out[1][1]):
            raise SpecError("the two directions are parallel; the second gives the great circle toward which the "
                            "second joint lies", "dimensions.placement")
        return out

    # -- geometry of the shapes
    def arc(self, link: str, i: int, j: int) -> float:
        return arc_between(self.shape[link][i], self.shape[link][j])

    def ref(self, link: str, j: int) -> int | None:
        """The joint of `link` that gives the arc of joint j's absolute angle (None: none)."""
        s = self.shape[link]
        return next((i for i in self.carried[link] if i != j and not _parallel(s[i], s[j])), None)

    def multi(self, link: str) -> bool:
        return len(self.carried[link]) >= 2


# ---------------------------------------------------------------------- poses
class Invalid(Exception):
    """A seed that cannot be built (circles that do not meet)."""


class Pose:
    """Placed links (rotations from their shapes) and placed joints (frame coordinates)."""

    def __init__(self, prob: Problem) -> None:
        self.prob = prob
        self.rot: dict[str, FloatArray] = {}
        self.pos: dict[int, FloatArray] = {}
        self.how: dict[int, str] = {}
        self.guesses = 0

    def copy(self) -> Pose:
        other = Pose(self.prob)
        other.rot, other.pos, other.how = dict(self.rot), dict(self.pos), dict(self.how)
        other.guesses = self.guesses
        return other

    def placed(self, link: str) -> bool:
        if self.prob.multi(link):
            return link in self.rot
        return self.prob.carried[link][0] in self.pos

    def point(self, link: str, j: int) -> FloatArray:
        return np.asarray(self.rot[link] @ self.prob.shape[link][j], dtype=float)

    def ref_point(self, link: str, j: int, side: int) -> FloatArray | None:
        """The point giving the arc of joint j's angle on `link` (side 0: links[0]), if placed."""
        r = self.prob.ref(link, j)
        if r is not None:
            if link in self.rot:
                return self.point(link, r)
            return self.pos.get(r)
        if side == 0 and link == self.prob.frame and j in self.pos:
            return next(e for e in AXES if not _parallel(e, self.pos[j]))
        return None

    def angle(self, j: int) -> float:
        """The absolute angle of a placed joint whose links are placed (NaN: undefined)."""
        a, b = self.prob.jlinks[j]
        r0, r1 = self.ref_point(a, j, 0), self.ref_point(b, j, 1)
        if r0 is None or r1 is None:
            return math.nan
        return angle_about(self.pos[j], r0, r1)

    def sign(self, j: int) -> int:
        a, b = self.prob.jlinks[j]
        r0, r1 = self.ref_point(a, j, 0), self.ref_point(b, j, 1)
        if r0 is None or r1 is None:
            return 0
        d = _det(r0, r1, self.pos[j])
        return 0 if abs(d) <= PARALLEL else (1 if d > 0 else -1)

    def set_link(self, link: str, rot: FloatArray, exact: bool, why: str) -> None:
        self.rot[link] = rot
        for j in self.prob.carried[link]:
            p = self.point(link, j)
            if j in self.pos:
                miss = arc_between(p, self.pos[j])
                if exact and math.degrees(miss) > ARC_TOL_DEG:
                    raise self.prob_error(
                        f"the dimensions do not close: link {link!r}, placed {why}, puts joint "
                        f"{self.prob.names[j]!r} {_deg(miss)} degrees from where {self.how[j]} puts it; check the "
                        f"arcs of {link!r} and of the links between it and {self.prob.names[j]!r}")
            else:
                self.pos[j], self.how[j] = p, f"link {link!r}"

    def prob_error(self, reason: str) -> SpecError:
        return SpecError(reason, "dimensions")


# ---------------------------------------------------------------------- the steps
Chooser = Callable[[str, int], int]


def place_frame(prob: Problem, pose: Pose) -> None:
    frame = prob.frame
    js = prob.carried[frame]
    s = prob.shape[frame]
    pair = next(((i, j) for p, i in enumerate(js) for j in js[p + 1:] if not _parallel(s[i], s[j])), None)
    if pair is None:
        rot = np.eye(3)
    else:
        i, j = pair
        g = prob.arc(frame, i, j)
        rot = _fit(s[i], s[j], np.array([math.cos(g / 2), -math.sin(g / 2), 0.0]),
                   np.array([math.cos(g / 2), math.sin(g / 2), 0.0]))
    if len(prob.placement) == 1:
        (i, target), = prob.placement
        rot = _turn(rot @ s[i], target) @ rot
    elif len(prob.placement) == 2:
        (i, p), (j, q) = prob.placement
        if _parallel(s[i], s[j]):
            raise SpecError(f"joints {prob.names[i]!r} and {prob.names[j]!r} are parallel on the frame: their "
                            "directions cannot both be set", "dimensions.placement")
        rot = _fit(s[i], s[j], p, q)
    pose.set_link(frame, rot, True, "by the placement")
    if not prob.multi(frame):
        pose.pos[js[0]] = rot @ s[js[0]]
        pose.how[js[0]] = "the placement"


def _step_links(prob: Problem, pose: Pose, exact: bool) -> bool:
    for link in prob.links:
        if not prob.multi(link) or link in pose.rot:
            continue
        s = prob.shape[link]
        have = [j for j in prob.carried[link] if j in pose.pos]
        pair = next(((i, j) for p, i in enumerate(have) for j in have[p + 1:] if not _parallel(s[i], s[j])), None)
        if pair is not None:
            i, j = pair
            if exact:
                want, got = prob.arc(link, i, j), arc_between(pose.pos[i], pose.pos[j])
                if abs(math.degrees(want - got)) > ARC_TOL_DEG:
                    n = prob.names
                    raise pose.prob_error(
                        f"the dimensions do not close at link {link!r}: its arc {n[i]}-{n[j]} is {_deg(want)} degrees, "
                        f"but {pose.how[i]} and {pose.how[j]} put {n[i]!r} and {n[j]!r} {_deg(got)} degrees apart")
            pose.set_link(link, _fit(s[i], s[j], pose.pos[i], pose.pos[j]), exact,
                          f"by joints {prob.names[i]!r} and {prob.names[j]!r}")
            return True
        if have and all(_parallel(s[have[0]], s[j]) for j in prob.carried[link]):  # a coaxial link
            i = have[0]
            pose.set_link(link, _turn(s[i], pose.pos[i]), exact, f"by joint {prob.names[i]!r}")
            return True
    return False


def _step_coaxial(prob: Problem, pose: Pose) -> bool:
    for x in range(len(prob.names)):
        if x in pose.pos:
            continue
        for link in prob.jlinks[x]:
            s = prob.shape[link]
            for p in prob.carried[link]:
                if p != x and p in pose.pos and _parallel(s[p], s[x]):
                    pose.pos[x] = pose.pos[p] * float(np.sign(np.dot(s[p], s[x])))
                    pose.how[x] = f"its link {link!r} (coaxial with {prob.names[p]!r})"
                    return True
    return False


def _swing_link(prob: Problem, pose: Pose, u: int, angle: float, exact: bool, why: str) -> bool:
    """Place the unplaced link of joint u, turned by `angle` (the absolute angle) from the placed one."""
    a, b = prob.jlinks[u]
    side = 1 if pose.placed(a) else 0
    fixed, free = (a, b) if side == 1 else (b, a)
    if not prob.multi(free):
        return False
    pu = pose.pos[u]
    ref = pose.ref_point(fixed, u, 1 - side)
    r = prob.ref(free, u)
    if r is None:  # the free link's joints are all coaxial with u
        pose.set_link(free, _turn(prob.shape[free][u], pu), exact, why)
        return True
    if ref is None:
        if exact:
            raise pose.prob_error(f"the angle of joint {prob.names[u]!r} is undefined: link {fixed!r} carries no "
                                  f"other joint that is not parallel to it")
        ref = cross3(pu, AXES[int(np.argmin(np.abs(pu)))])
    target = swing(pu, ref, prob.arc(free, u, r), angle if side == 1 else -angle)
    pose.set_link(free, _fit(prob.shape[free][u], prob.shape[free][r], pu, np.asarray(target)), exact, why)
    return True


def _step_inputs(prob: Problem, pose: Pose, exact: bool) -> bool:
    for u in prob.inputs:
        if u not in pose.pos:
            continue
        a, b = prob.jlinks[u]
        if pose.placed(a) and pose.placed(b):
            continue
        if (pose.placed(a) or pose.placed(b)) and _swing_link(prob, pose, u, prob.angles[u], exact,
                                                              f"by the angle of input {prob.names[u]!r}"):
            return True
    return False


def _step_dyad(prob: Problem, pose: Pose, exact: bool, choose: Chooser | None) -> bool:
    n = prob.names
    for x in range(len(n)):
        if x in pose.pos:
            continue
        l0, l1 = prob.jlinks[x]
        if not (prob.multi(l0) and prob.multi(l1)):
            continue
        p = next((j for j in prob.carried[l0] if j in pose.pos), None)
        q = next((j for j in prob.carried[l1] if j in pose.pos), None)
        if p is None or q is None or _parallel(pose.pos[p], pose.pos[q]):
            continue
        ap, aq = prob.arc(l0, p, x), prob.arc(l1, q, x)
        cands = []
        for sign in (1.0, -1.0):
            m, _ = circle_intersection(pose.pos[p], pose.pos[q], math.cos(ap), math.cos(aq), sign,
                                       atol=1e-14 if exact else math.inf)  # a seed: the nearest point
            if not np.isnan(m[0]):
                cands.append(np.asarray(m, dtype=float))
        if not cands:
            if not exact:
                raise Invalid
            span = arc_between(pose.pos[p], pose.pos[q])
            raise pose.prob_error(
                f"the dimensions do not close at joint {n[x]!r}: it is {_deg(ap)} degrees from {n[p]!r} on link "
                f"{l0!r} and {_deg(aq)} from {n[q]!r} on link {l1!r}, but {n[p]!r} and {n[q]!r} are {_deg(span)} "
                f"apart ({pose.how[p]}, {pose.how[q]}): two arcs meet across a span only where |a - b| <= span <= "
                f"a + b and a + b + span <= 360; check the arcs of {l0!r}, {l1!r} and the input angles")
        if len(cands) == 2 and arc_between(cands[0], cands[1]) < 1e-12:
            cands = cands[:1]
        trials = []
        for c in cands:
            trial = pose.copy()
            trial.pos[x], trial.how[x] = c, f"the dyad {l0!r}-{l1!r}"
            for link, j in ((l0, p), (l1, q)):
                trial.set_link(link, _fit(prob.shape[link][j], prob.shape[link][x], trial.pos[j], c), False, "")
            trials.append(trial)
        prefer = None
        if len(trials) == 2:  # x's branch decides; where it cannot, the first joint's whose branch can
            for j in [x, *(j for j in range(len(n)) if j != x)]:
                if j in trials[0].pos and j in trials[1].pos:
                    signs = [t.sign(j) for t in trials]
                    if len(set(signs)) == 2 and 0 not in signs:
                        prefer = signs.index(prob.branches.get(j, 1))
                        break
        if len(trials) == 1:
            pick = 0
        elif choose is not None:  # a seed: both, the branch's first
            pick = (prefer or 0) ^ choose("dyad", 2)
        elif prefer is not None:
            pick = prefer
        else:
            continue  # the branch does not tell the two apart here: try another step
        chosen = trials[pick]
        pose.pos[x], pose.how[x] = chosen.pos[x], chosen.how[x]
        for link in (l0, l1):
            pose.set_link(link, chosen.rot[link], exact, f"by the dyad at {n[x]!r}")
        return True
    return False


def construct(prob: Problem, pose: Pose, exact: bool, choose: Chooser | None = None) -> None:
    """Run the constructive steps until none applies (the seeds guess joint angles then)."""
    while True:
        if (_step_links(prob, pose, exact) or _step_coaxial(prob, pose) or _step_inputs(prob, pose, exact)
                or _step_dyad(prob, pose, exact, choose)):
            continue
        if choose is None or all(pose.placed(link) for link in prob.links):
            return
        if not _guess_angle(prob, pose, choose):
            return


def _guess_angle(prob: Problem, pose: Pose, choose: Chooser) -> bool:
    """Seeds: turn the first link that can only turn about a placed joint by a guessed angle."""
    for u in range(len(prob.names)):
        a, b = prob.jlinks[u]
        if u in pose.pos and pose.placed(a) != pose.placed(b):
            n = SEED_ANGLES[min(pose.guesses, len(SEED_ANGLES) - 1)]
            angle = -math.pi + 2 * math.pi * (choose("angle", n) + 0.5) / n
            if _swing_link(prob, pose, u, angle, False, f"a guessed angle at {prob.names[u]!r}"):
                pose.guesses += 1
                return True
    return False
