"""`spherikin new FAMILY`: a mechanism file from a family's dimensions, one command per family.

Every command takes only its family's dimensions (degrees), and ``--out``, ``--branch``
(and the family's other signs), ``--name`` and ``--force``. The file is validated before it
is written and read back after; a four-bar's spherical Grashof class is printed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any

import typer
import typer.core

from ..errors import InputError
from ._app import Lazy, app, console
from .analyze import grashof_line

families = Lazy("spherikin.families")


class _Families(typer.core.TyperGroup):
    """The family commands; an unknown family is an error that lists the families."""

    def resolve_command(self, ctx: Any, args: list[str]) -> Any:
        name = args[0] if args else ""
        if name and not name.startswith("-") and self.get_command(ctx, name) is None:
            raise InputError(f"unknown family {name!r}; families are {', '.join(families.FAMILIES)} "
                             "(see spherikin new --help)")
        return super().resolve_command(ctx, args)

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        return super().get_command(ctx, cmd_name) or super().get_command(ctx, cmd_name.lower())

    def list_commands(self, ctx: Any) -> list[str]:
        return list(families.FAMILIES)  # in the families' order, not sorted


new_app = typer.Typer(
    name="new",
    cls=_Families,
    no_args_is_help=True,
    add_completion=False,
    help="Write a mechanism file from a family's dimensions: arcs and angles in degrees. "
         "`spherikin new FAMILY --help` lists the options of one family.",
)
app.add_typer(new_app, name="new")

Out = Annotated[Path, typer.Option("--out", "-o", help="The mechanism file to write (.yaml, .yml or .json).")]
Name = Annotated[str | None, typer.Option(help="The mechanism's name in the file.")]
Force = Annotated[bool, typer.Option("--force", help="Overwrite the file if it exists.")]
Open = Annotated[int, typer.Option(help="Assembly branch: +1 open, -1 crossed.")]


def _deg(text: str) -> Any:
    """A required dimension in degrees (None until given: every missing one is named at once)."""
    return typer.Option(help=f"{text}, degrees (required).")


def _sign(text: str) -> Any:
    return typer.Option(help=f"{text} (+1 or -1).")


def _check_out(out: Path, force: bool) -> str:
    suffix = out.suffix.lower()
    if suffix not in (".yaml", ".yml", ".json"):
        raise InputError(f"--out {str(out)!r}: expected a .yaml, .yml or .json file")
    if out.exists() and not force:
        raise InputError(f"--out {str(out)!r}: the file exists; give --force to overwrite it")
    if out.parent and not out.parent.exists():
        raise InputError(f"--out {str(out)!r}: the directory {str(out.parent)!r} does not exist")
    return suffix


def _need(family: str, **values: float | None) -> list[float]:
    """The given dimensions in radians; an error naming every missing one."""
    missing = [k for k, v in values.items() if v is None]
    if missing:
        raise InputError(f"{family}: missing {', '.join('--' + m.replace('_', '-') for m in missing)}; see "
                         f"spherikin new {family} --help")
    return [math.radians(v) for v in values.values() if v is not None]


def _call(family: Callable[..., dict[str, Any]], dims: list[float], **options: Any) -> dict[str, Any]:
    """A family's file from its dimensions (radians, in the family's order) and options."""
    return family(*dims, **options)


def _write(family: str, data: dict[str, Any], out: Path, suffix: str) -> None:
    from ..kinematics.grashof import four_bar_grashof
    from ..spec import load_file, mechanism_from_dict

    mechanism_from_dict(data, source=f"{family} family")  # validate before writing
    text = families.dump_text(data, suffix)
    try:
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise InputError(f"--out {str(out)!r}: cannot write: {exc.strerror}") from None
    written = load_file(out)  # the written file validates
    console.print(f"wrote {out}", highlight=False)
    grashof = four_bar_grashof(written)
    if grashof is not None:
        console.print(grashof_line(grashof), highlight=False)


@new_app.command("four-bar")
def four_bar_command(
    out: Out,
    ground: Annotated[float | None, _deg("Ground arc A-D")] = None,
    crank: Annotated[float | None, _deg("Crank arc A-B")] = None,
    coupler: Annotated[float | None, _deg("Coupler arc B-C")] = None,
    rocker: Annotated[float | None, _deg("Rocker arc C-D")] = None,
    input_angle: Annotated[float | None, _deg("Input angle at A from arc A-D to arc A-B, right-handed about A")] = None,
    branch: Open = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical four-bar (RRRR): ground, crank, coupler, rocker; input A."""
    suffix = _check_out(out, force)
    g, c, k, r, a = _need("four-bar", ground=ground, crank=crank, coupler=coupler, rocker=rocker,
                          input_angle=input_angle)
    _write("four-bar", families.four_bar(g, c, k, r, a, branch=branch, name=name), out, suffix)


@new_app.command("slider-crank")
def slider_crank_command(
    out: Out,
    ground: Annotated[float | None, _deg("Arc from the crank pivot A to the guide's axis D")] = None,
    crank: Annotated[float | None, _deg("Crank arc A-B")] = None,
    coupler: Annotated[float | None, _deg("Coupler arc B-C")] = None,
    input_angle: Annotated[float | None, _deg("Input angle at A from arc A-D to arc A-B, right-handed about A")] = None,
    rocker: Annotated[float, typer.Option(help="The guide's angular radius (arc C-D), degrees.")] = 90.0,
    branch: Open = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical slider-crank (RRRP): a block sliding along a circular guide on the ground."""
    suffix = _check_out(out, force)
    g, c, k, a = _need("slider-crank", ground=ground, crank=crank, coupler=coupler, input_angle=input_angle)
    data = families.slider_crank(g, c, k, a, rocker=math.radians(rocker), branch=branch, name=name)
    _write("slider-crank", data, out, suffix)


@new_app.command("5r")
def five_r_command(
    out: Out,
    ground: Annotated[float | None, _deg("Ground arc A1-A2")] = None,
    proximal1: Annotated[float | None, _deg("Arc A1-B1")] = None,
    distal1: Annotated[float | None, _deg("Arc B1-C")] = None,
    distal2: Annotated[float | None, _deg("Arc C-B2")] = None,
    proximal2: Annotated[float | None, _deg("Arc B2-A2")] = None,
    input_angle1: Annotated[float | None, _deg("Input angle at A1 from arc A1-A2 to arc A1-B1, right-handed")] = None,
    input_angle2: Annotated[float | None, _deg("Input angle at A2 from arc A2-A1 to arc A2-B2, right-handed")] = None,
    branch: Annotated[int, typer.Option(help="+1: C on the other side of the great circle B1-B2 from the base; "
                                             "-1 the same side.")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical 5R (two dof): inputs A1 and A2 on the ground."""
    suffix = _check_out(out, force)
    g, p1, d1, d2, p2, a1, a2 = _need("5r", ground=ground, proximal1=proximal1, distal1=distal1, distal2=distal2,
                                      proximal2=proximal2, input_angle1=input_angle1, input_angle2=input_angle2)
    _write("5r", families.five_r(g, p1, d1, d2, p2, a1, a2, branch=branch, name=name), out, suffix)


@new_app.command("3-rrr")
def three_rrr_command(
    out: Out,
    proximal: Annotated[float | None, _deg("Arc A_i-B_i of every leg")] = None,
    distal: Annotated[float | None, _deg("Arc B_i-C_i of every leg")] = None,
    base_cone: Annotated[float | None, _deg("Half-angle of the cone of the base axes A_i about x")] = None,
    platform_cone: Annotated[float | None, _deg("Half-angle of the cone of the platform axes C_i about x")] = None,
    platform_twist: Annotated[float, typer.Option(help="Turn of the platform axes from the base axes about x at the "
                                                       "home pose, degrees.")] = 60.0,
    agile_eye: Annotated[bool, typer.Option("--agile-eye", help="The Agile Eye (every arc 90, orthogonal axes); "
                                                                "no other dimension.")] = False,
    branch: Annotated[int, typer.Option(help="Working mode of every leg: the side of A_i x C_i of B_i.")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical 3-RRR parallel wrist (three dof) at its home pose."""
    suffix = _check_out(out, force)
    if agile_eye:
        given = [k for k, v in {"proximal": proximal, "distal": distal, "base_cone": base_cone,
                                "platform_cone": platform_cone}.items() if v is not None]
        if given:
            raise InputError(f"--agile-eye takes no dimensions; got {', '.join('--' + g.replace('_', '-') for g in given)}")
        data = families.agile_eye(name=name)
    else:
        p, d, b, c = _need("3-rrr", proximal=proximal, distal=distal, base_cone=base_cone, platform_cone=platform_cone)
        data = families.three_rrr(p, d, b, c, math.radians(platform_twist), branch=branch, name=name)
    _write("3-rrr", data, out, suffix)


@new_app.command("watt")
def watt_command(
    out: Out,
    ad: Annotated[float | None, _deg("Ground arc A-D")] = None,
    ag: Annotated[float | None, _deg("Ground arc A-G")] = None,
    dg: Annotated[float | None, _deg("Ground arc D-G")] = None,
    ab: Annotated[float | None, _deg("Crank arc A-B")] = None,
    bc: Annotated[float | None, _deg("Coupler arc B-C")] = None,
    cd: Annotated[float | None, _deg("Rocker arc C-D")] = None,
    de: Annotated[float | None, _deg("Rocker arc D-E")] = None,
    ce: Annotated[float | None, _deg("Rocker arc C-E")] = None,
    ef: Annotated[float | None, _deg("Rod arc E-F")] = None,
    fg: Annotated[float | None, _deg("Output arc F-G")] = None,
    input_angle: Annotated[float | None, _deg("Input angle at A from arc A-D to arc A-B, right-handed about A")] = None,
    branch: Annotated[int, _sign("+1: the four-bar A-B-C-D open (C and A on opposite sides of B-D), -1 crossed")] = 1,
    branch2: Annotated[int, _sign("+1: the four-bar D-E-F-G open (F and D on opposite sides of E-G), -1 crossed")] = 1,
    ground_side: Annotated[int, _sign("The sign of det[A, D, G]: +1 A, D, G counterclockwise seen from outside")] = 1,
    rocker_side: Annotated[int, _sign("The sign of det[C, D, E]")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical Watt six-bar: ternary ground (A, D, G) and rocker (C, D, E) joined at D; input A."""
    suffix = _check_out(out, force)
    dims = _need("watt", ad=ad, ag=ag, dg=dg, ab=ab, bc=bc, cd=cd, de=de, ce=ce, ef=ef, fg=fg, input_angle=input_angle)
    data = _call(families.watt, dims, branch=branch, branch2=branch2, ground_side=ground_side, rocker_side=rocker_side,
                         name=name)
    _write("watt", data, out, suffix)


@new_app.command("stephenson")
def stephenson_command(
    out: Out,
    ad: Annotated[float | None, _deg("Ground arc A-D")] = None,
    ag: Annotated[float | None, _deg("Ground arc A-G")] = None,
    dg: Annotated[float | None, _deg("Ground arc D-G")] = None,
    ab: Annotated[float | None, _deg("Crank arc A-B")] = None,
    bc: Annotated[float | None, _deg("Coupler arc B-C")] = None,
    be: Annotated[float | None, _deg("Coupler arc B-E")] = None,
    ce: Annotated[float | None, _deg("Coupler arc C-E")] = None,
    cd: Annotated[float | None, _deg("Rocker arc C-D")] = None,
    ef: Annotated[float | None, _deg("Rod arc E-F")] = None,
    fg: Annotated[float | None, _deg("Output arc F-G")] = None,
    input_angle: Annotated[float | None, _deg("Input angle at A from arc A-D to arc A-B, right-handed about A")] = None,
    branch: Annotated[int, _sign("+1: the four-bar A-B-C-D open (C and A on opposite sides of B-D), -1 crossed")] = 1,
    branch2: Annotated[int, _sign("+1: F on the other side of E-G from the midpoint of A and D, -1 the same side")] = 1,
    ground_side: Annotated[int, _sign("The sign of det[A, D, G]: +1 A, D, G counterclockwise seen from outside")] = 1,
    coupler_side: Annotated[int, _sign("The sign of det[B, C, E]")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical Stephenson six-bar: ternary ground (A, D, G) and coupler (B, C, E), not joined; input A."""
    suffix = _check_out(out, force)
    dims = _need("stephenson", ad=ad, ag=ag, dg=dg, ab=ab, bc=bc, be=be, ce=ce, cd=cd, ef=ef, fg=fg,
                 input_angle=input_angle)
    data = _call(families.stephenson, dims, branch=branch, branch2=branch2, ground_side=ground_side,
                               coupler_side=coupler_side, name=name)
    _write("stephenson", data, out, suffix)


@new_app.command("shaper")
def shaper_command(
    out: Out,
    ad: Annotated[float | None, _deg("Frame arc A-D")] = None,
    ab: Annotated[float | None, _deg("Crank arc A-B")] = None,
    de: Annotated[float | None, _deg("Rocker arc D-E")] = None,
    ef: Annotated[float | None, _deg("Rod arc E-F")] = None,
    a_guide: Annotated[float | None, _deg("Arc from A to the guide's pole")] = None,
    d_guide: Annotated[float | None, _deg("Arc from D to the guide's pole")] = None,
    input_angle: Annotated[float | None, _deg("Input angle at A from arc A-D to arc A-B, right-handed about A")] = None,
    b_slot: Annotated[float, typer.Option(help="Arc from the block's pin B to the slot's pole, degrees.")] = 90.0,
    d_slot: Annotated[float, typer.Option(help="Arc from D to the slot's pole, degrees.")] = 90.0,
    e_slot: Annotated[float, typer.Option(help="Arc from E to the slot's pole, degrees.")] = 90.0,
    f_guide: Annotated[float, typer.Option(help="Arc from the ram's pin F to the guide's pole, degrees.")] = 90.0,
    branch: Annotated[int, _sign("The sign of det[B, D, slot]: which pole the slot has")] = 1,
    branch2: Annotated[int, _sign("The sign of det[E, guide, F]: which point of the guide the pin F is")] = 1,
    frame_side: Annotated[int, _sign("The sign of det[A, D, guide]")] = 1,
    rocker_side: Annotated[int, _sign("The sign of det[slot, D, E]")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical shaper (the paper's Fig. 6): crank, block in the rocker's slot, rod, ram on a guide; input A."""
    suffix = _check_out(out, force)
    dims = _need("shaper", ad=ad, ab=ab, de=de, ef=ef, a_guide=a_guide, d_guide=d_guide, input_angle=input_angle)
    data = _call(families.shaper, dims, b_slot=math.radians(b_slot), d_slot=math.radians(d_slot),
                           e_slot=math.radians(e_slot), f_guide=math.radians(f_guide), branch=branch,
                           branch2=branch2, frame_side=frame_side, rocker_side=rocker_side, name=name)
    _write("shaper", data, out, suffix)


@new_app.command("3-rrp")
def three_rrp_command(
    out: Out,
    proximal: Annotated[float | None, _deg("Crank arc A_i-B_i of every leg")] = None,
    base_cone: Annotated[float | None, _deg("Half-angle of the cone of the base axes A_i about x")] = None,
    platform_cone: Annotated[float | None, _deg("Half-angle of the cone of the guides' poles S_i about x")] = None,
    distal: Annotated[float, typer.Option(help="Arc from the block's pin B_i to its guide's pole S_i, degrees (90: "
                                               "a great-circle guide through the pin).")] = 90.0,
    platform_twist: Annotated[float, typer.Option(help="Turn of the guides' poles from the base axes about x at the "
                                                       "home pose, degrees.")] = 60.0,
    branch: Annotated[int, typer.Option(help="Working mode of every leg: the side of A_i x S_i of B_i.")] = 1,
    name: Name = None,
    force: Force = False,
) -> None:
    """Spherical 3-RRP parallel mechanism (the paper's Fig. 15, three dof) at its home pose."""
    suffix = _check_out(out, force)
    p, b, c = _need("3-rrp", proximal=proximal, base_cone=base_cone, platform_cone=platform_cone)
    data = families.three_rrp(p, b, c, distal=math.radians(distal), platform_twist=math.radians(platform_twist),
                              branch=branch, name=name)
    _write("3-rrp", data, out, suffix)
