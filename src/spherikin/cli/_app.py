"""Shared pieces of the command line: the Typer app, loading, argument parsing, output."""

from __future__ import annotations

import functools
import inspect
import json
import math
import os
import signal
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

import typer
import typer.core
from rich.console import Console

from ..errors import InputError
from ..version import version

if TYPE_CHECKING:
    from ..model import Mechanism



#: The most steps of one NAME=START:STOP:STEP range of a sweep or map: a sweep's most
#: samples (:data:`spherikin.sweeps.grid.MAX_SAMPLES`, not imported here: the sweeps are
#: heavy; the grid streams to its file in bounded memory).
MAX_RANGE_STEPS = 100_000_000
#: The most steps of a path (`trace`: every pose is kept in memory and written out).
MAX_PATH_STEPS = 10_000_000

def one_line_paragraphs(text: str) -> str:
    """A docstring as help text: each paragraph's line breaks become spaces.

    Typer's rich help keeps a docstring's single line breaks in the list of commands,
    which then breaks mid-sentence at any width; rich wraps the joined text to the width
    instead. Paragraphs (blank-line separated) and ``\b`` blocks stay as they are.
    """
    paragraphs = inspect.cleandoc(text).split("\n\n")
    return "\n\n".join(p if p.startswith("\b") else " ".join(p.split()) for p in paragraphs)


def _one_line_help(typer_app: typer.Typer) -> None:
    """Give every command and group of `typer_app`, its sub-apps' included, the help
    :func:`one_line_paragraphs` of its docstring (or ``help=``)."""
    for info in typer_app.registered_commands:
        text = info.help if isinstance(info.help, str) else inspect.getdoc(info.callback)
        if text:
            info.help = one_line_paragraphs(text)
    for group in typer_app.registered_groups:
        sub = group.typer_instance
        for holder in (group, sub.info if sub is not None else None):
            if holder is not None and isinstance(holder.help, str):
                holder.help = one_line_paragraphs(holder.help)
        if sub is not None:
            _one_line_help(sub)


class _App(typer.Typer):
    """The Typer app whose commands' and groups' help has no forced line breaks
    (:func:`_one_line_help`, applied when the command line runs), and whose every
    command checks its output paths before it starts (:func:`_guard_outputs`)."""

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        _one_line_help(self)
        _guard_outputs(self)
        _SAID.clear()
        status = super().__call__(*args, **kwargs)
        if status == 130 and not _SAID and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            err_console.print("interrupted", highlight=False)  # Ctrl-C in typer's parsing or a callback
        return status


#: Whether "interrupted" has been said in this run (by a command's wrapper).
_SAID: list[bool] = []


# ---------------------------------------------------------------------- output paths
#: The parameters of the commands that name files they write, and those that name files
#: they read (a mechanism file, a dataset); ``write`` is ``modes --write N FILE``.
OUTPUT_PARAMETERS = ("out", "history")
INPUT_PARAMETERS = ("mech", "data")


def _guard_outputs(typer_app: typer.Typer) -> None:
    """Wrap every command of `typer_app` (its groups' included) so that it runs
    :func:`check_outputs` on its arguments before its body."""
    for info in typer_app.registered_commands:
        callback = info.callback
        if callback is not None and not getattr(callback, "_outputs_checked", False):
            info.callback = _checking_outputs(callback)
    for group in typer_app.registered_groups:
        if group.typer_instance is not None:
            _guard_outputs(group.typer_instance)


def _checking_outputs(callback: Callable[..., Any]) -> Callable[..., Any]:
    @functools.wraps(callback)
    def run(*args: Any, **kwargs: Any) -> Any:
        check_outputs(kwargs)
        try:
            return callback(*args, **kwargs)
        except KeyboardInterrupt:
            # one line, unless the command said where its results are (it then hands the
            # next Ctrl-C to spherikin.interrupts.exit_on_next_interrupt)
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler and not _SAID:
                err_console.print("interrupted", highlight=False)
                _SAID.append(True)
            raise

    run._outputs_checked = True  # type: ignore[attr-defined]
    return run


def check_outputs(arguments: dict[str, Any]) -> None:
    """Check a command's output paths (:data:`OUTPUT_PARAMETERS`, ``write``) before any work:
    :func:`check_output` each, against the files the command reads (:data:`INPUT_PARAMETERS`
    that are existing files; a built-in's name is none).

    Raises
    ------
    InputError
    """
    inputs = [Path(v) for name in INPUT_PARAMETERS if isinstance(v := arguments.get(name), (str, os.PathLike))
              and _is_file(v)]
    for name in OUTPUT_PARAMETERS:
        value = arguments.get(name)
        if isinstance(value, (str, os.PathLike)) and os.fspath(value) != "-":
            check_output(Path(value), inputs, name)
    write = arguments.get("write")
    if isinstance(write, tuple) and len(write) == 2:
        check_output(Path(write[1]), inputs, "write", key=str(write[0]))


def _is_file(path: str | os.PathLike[str]) -> bool:
    try:
        return bool(os.fspath(path)) and Path(path).is_file()
    except OSError:  # a name too long: the command says so when it reads it
        return False


def _limit(path: Path, name: str, default: int) -> int:
    """``os.pathconf`` of the nearest existing directory of `path` (`default` where unknown)."""
    for where in (path.parent, *path.parent.parents):
        if where.is_dir():
            try:
                return int(os.pathconf(where, name))
            except (OSError, ValueError):
                return default
    return default


def check_output(path: Path, inputs: list[Path], argument: str = "out", key: str | None = None) -> None:
    """Refuse an output path that would overwrite an input or cannot be a file.

    Refused: a path that is, or resolves to (a link, ``..``), one of `inputs`; a file name
    or path longer than the file system allows; a directory; a path whose directory does
    not exist or is not a directory.

    Raises
    ------
    InputError
        ``argument`` (the flag's parameter), ``value`` the path (with `key`, the
        item of the option: the mode of ``--write N FILE``).
    """
    def refuse(reason: str) -> InputError:
        return InputError(reason, argument, value=str(path)) if key is None else \
            InputError(f"{str(path)!r}: {reason}", argument, key=key)

    name_max, path_max = _limit(path, "PC_NAME_MAX", 255), _limit(path, "PC_PATH_MAX", 4096)
    if len(os.fsencode(path.name)) > name_max:
        raise refuse(f"the file name is {len(os.fsencode(path.name)):,} bytes long; this file system allows {name_max}")
    if len(os.fsencode(os.path.abspath(path))) >= path_max:
        raise refuse(f"the path is longer than this system allows ({path_max} bytes)")
    try:
        for source in inputs:
            same = path.resolve() == source.resolve()
            if not same and path.exists():
                same = os.path.samefile(path, source)
            if same:
                raise refuse(f"is the input file {str(source)!r}; writing it would destroy it, give another file name")
        if path.is_dir():
            raise refuse("is a directory, expected a file")
        parent = path.parent
        if not parent.exists():
            raise refuse(f"the directory {str(parent)!r} does not exist")
        if not parent.is_dir():
            raise refuse(f"{str(parent)!r} is not a directory")
    except OSError as exc:  # a name in the path too long, a loop of links, no permission
        raise refuse(f"cannot be written: {exc.strerror or exc}") from None


app = _App(
    name="spherikin",
    help="Kinematic and singularity analysis of spherical mechanisms by instant poles.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _flag_type(self: typer.core.TyperOption, ctx: Any) -> str | None:
    """The type shown beside an option in ``--help``: none for a flag.

    Typer's rich help panel prints every option's type, flags included (``--json
    <bool>``), although its plain help, like click's, shows a flag bare. A flag takes no
    value, so it gets no type here; every other option keeps typer's own.
    """
    if self.is_flag or self.count:
        return None
    return _TYPER_DISPLAY_TYPE(self, ctx)


_TYPER_DISPLAY_TYPE = typer.core.TyperOption.display_type_rich
setattr(typer.core.TyperOption, "display_type_rich", _flag_type)  # noqa: B010  (one place, for every command)


def version_string() -> str:
    """``spherikin X.Y.Z``: the installed distribution's version (``spherikin.__version__``)."""
    return f"spherikin {version()}"


def _show_version(value: bool) -> None:
    if value:
        console.print(version_string(), highlight=False)
        raise typer.Exit(0)


@app.callback()
def _main_options(
    version: bool = typer.Option(False, "--version", is_eager=True, callback=_show_version,
                                 help="Print the version and exit."),
) -> None:
    """Kinematic and singularity analysis of spherical mechanisms by instant poles."""
    install_compile_notice()


# No emoji codes: messages quote file contents and arguments (``A=a:b:c`` must not become
# an emoji); names are escaped from markup where they are printed.
console = Console(emoji=False)
err_console = Console(stderr=True, emoji=False)


# ---------------------------------------------------------------------- no silent waits
def compile_notice(estimate: float | None = None) -> Callable[[Any], Any]:
    """The notice of a kernel compilation (:func:`spherikin.backends.jit.on_compile`).

    It prints one line on standard error, ``compiling kernels, first run only, about N
    s``, and shows a spinner on a terminal while the compilation runs. N is the
    kernel's estimate from :mod:`spherikin.backends.warm`; with `estimate` (the time
    of all of them) the line is printed for the first kernel only. numba raises no
    compile event for a kernel it loads from its cache: nothing shows once it is warm.
    """
    said: list[bool] = []

    @contextmanager
    def notice(kernel: Any) -> Iterator[None]:
        from ..backends.warm import compile_seconds

        if estimate is None or not said:
            seconds = compile_seconds(kernel) if estimate is None else estimate
            err_console.print(f"compiling kernels, first run only, about {seconds:.0f} s", highlight=False)
            said.append(True)
        with err_console.status("compiling kernels (kept in numba's cache for the next runs)"):
            yield

    return notice


def install_compile_notice(estimate: float | None = None) -> None:
    """Announce each compilation of a kernel on a cold cache by :func:`compile_notice`."""
    from ..backends.notice import request

    request(compile_notice(estimate))


@app.command("warm", hidden=True)
def warm_command() -> None:
    """Compile the kernels now, or load them from numba's cache, so that no later command waits (`make install` runs it)."""
    from ..backends.warm import COMPILE_SECONDS
    from ._warm import warm_all

    install_compile_notice(sum(COMPILE_SECONDS.values()))
    try:
        seconds = warm_all()
    finally:
        install_compile_notice()
    console.print(f"kernels ready ({seconds:.1f} s)", highlight=False)


__all__ = [
    "FLAGS",
    "MAX_INPUT_DEG",
    "MECH_HELP",
    "app",
    "check_input_angle",
    "check_output",
    "check_outputs",
    "check_tol",
    "compile_notice",
    "console",
    "err_console",
    "flag_message",
    "install_compile_notice",
    "load",
    "one_line_paragraphs",
    "parse_input_ranges",
    "parse_input_values",
    "print_json",
]

MECH_HELP = "A mechanism file (YAML or JSON) or the name of a built-in (see `spherikin list`)."

#: Largest accepted input angle on the command line, degrees from the file's pose (100
#: turns): beyond it the path from the file's pose is too long to follow accurately.
MAX_INPUT_DEG = 36_000.0


#: The command-line flag of each library argument named by an :class:`InputError`
#: (``argument``); an argument not listed is shown as ``--`` and its name with dashes.
FLAGS = {
    "ranges": "--input",
    "inputs": "--input",
    "values": "--input",
    "held": "--hold",
    "parameters": "--param",
    "dimensions": "--dim",
    "submechanism": "--submechanism",
    "data": "--data",
}


def flag_message(exc: Exception) -> str:
    """The message of a library error in the command line's words.

    An :class:`InputError` names the library argument at fault (``argument``), the item
    of it (``key``) and the value; here the argument becomes its flag, e.g.
    ``ranges['A']: ...`` becomes ``--input A: ...``. Other errors keep their message.
    """
    if not isinstance(exc, InputError) or exc.argument is None:
        return str(exc)
    flag = FLAGS.get(exc.argument, "--" + exc.argument.replace("_", "-"))
    if exc.key is not None:
        flag += f" {exc.key}"
    if exc.value is not None:
        flag += f" {exc.value!r}"
    return f"{flag}: {exc.reason}"


def load(mech: str) -> Mechanism:
    """Load a mechanism file or built-in; errors propagate as SpecError (exit 2)."""
    from ..spec import load_mechanism

    return load_mechanism(mech)


def check_tol(tol: float) -> float:
    """:func:`spherikin.analysis.check_tol`, imported when a command runs."""
    from ..analysis import check_tol as check

    return check(tol)


class Lazy:
    """A module imported at its first attribute access, so that ``spherikin --help``
    and the light commands do not import the numerical stack."""

    def __init__(self, name: str) -> None:
        self._name = name
        self._module: Any = None

    def __getattr__(self, attr: str) -> Any:
        if self._module is None:
            import importlib

            self._module = importlib.import_module(self._name)
        return getattr(self._module, attr)


def check_input_angle(item: str, degrees: float, option: str = "--input") -> None:
    """Reject angles beyond :data:`MAX_INPUT_DEG` in magnitude.

    Raises
    ------
    InputError
    """
    if abs(degrees) > MAX_INPUT_DEG:
        raise InputError(f"{option} {item!r}: expected at most {MAX_INPUT_DEG:g} degrees (100 turns) "
                         f"from the file's pose, got {degrees:g}")


INPUT_ABSOLUTE_HELP = ("NAME=DEG: set input joint NAME to the absolute joint angle DEG (the same as "
                       "--input NAME@DEG); see 'absolute angle' in the file format.")


def split_input(item: str) -> tuple[str, str, str, bool]:
    """``NAME=VALUE`` (an offset) or ``NAME@VALUE`` (absolute): (name, separator, value,
    absolute); the separator is empty where there is none."""
    at, eq = item.find("@"), item.find("=")
    absolute = at >= 0 and (eq < 0 or at < eq)
    name, sep, value = item.partition("@" if absolute else "=")
    return name.strip(), sep, value, absolute


def with_absolute(items: list[str] | None, absolute: list[str] | None, option: str = "--input-absolute") -> list[str]:
    """``--input`` items followed by the ``--input-absolute NAME=DEG`` items as ``NAME@DEG``.

    Raises
    ------
    InputError
        For an absolute item without ``=``.
    """
    out = list(items or [])
    for item in absolute or []:
        name, sep, value = item.partition("=")
        if not sep or "@" in item:
            raise InputError(f"{option} {item!r}: expected NAME=DEG, an absolute joint angle in degrees")
        out.append(f"{name}@{value}")
    return out


TRACE_POINT_HELP = ("LINK:X,Y,Z: follow the point X,Y,Z (frame coordinates at the file's pose, any length) "
                    "fixed to LINK: its path on the sphere, the coupler curve. Repeatable.")


def parse_trace_points(items: list[str] | None, mech: Mechanism,
                       option: str = "--trace-point") -> list[tuple[str, tuple[float, float, float]]]:
    """Parse ``LINK:X,Y,Z`` items: a link of `mech` and a finite, non-zero 3-vector.

    Raises
    ------
    InputError
    """
    out: list[tuple[str, tuple[float, float, float]]] = []
    for item in items or []:
        link, sep, rest = item.rpartition(":")
        parts = rest.split(",")
        if not sep or not link or len(parts) != 3:
            raise InputError(f"{option} {item!r}: expected LINK:X,Y,Z, e.g. {option} {mech.links[-1]}:1,0.2,0.1")
        if link not in mech.link_index:
            raise InputError(f"{option} {item!r}: no link {link!r}; links are {', '.join(mech.links)}")
        try:
            x, y, z = (float(p) for p in parts)
        except ValueError:
            raise InputError(f"{option} {item!r}: X, Y and Z must be numbers") from None
        n = math.hypot(x, y, z)
        if not all(math.isfinite(c) for c in (x, y, z)) or not n > 1e-12 or not math.isfinite(n):
            raise InputError(f"{option} {item!r}: expected a finite, non-zero direction")
        out.append((link, (x / n, y / n, z / n)))
    return out


def _absolute_offset(item: str, mech: Mechanism, name: str, degrees: float, option: str) -> float:
    """The offset (degrees, in (-180, 180]) that puts input `name` at the absolute angle `degrees`."""
    from ..kinematics.angles import absolute_at_file, wrap

    a0 = absolute_at_file(mech, name)
    if not math.isfinite(a0):
        raise InputError(f"{option} {item!r}: joint {name!r} has no absolute angle (one of its links carries no "
                         "other joint); give an offset NAME=DEG")
    return math.degrees(wrap(math.radians(degrees) - a0))


def parse_input_values(
    items: list[str] | None, mech: Mechanism, option: str = "--input", in_degrees: bool = False
) -> dict[str, float]:
    """Parse ``NAME=DEG`` items, checking NAME is an input joint.

    Returns radians, or degrees where `in_degrees`.

    Raises
    ------
    InputError
    """
    out: dict[str, float] = {}
    for item in items or []:
        name, sep, value, absolute = split_input(item)
        if not sep or not name:
            raise InputError(f"{option} {item!r}: expected NAME=DEG (an offset from the file's pose) or NAME@DEG "
                             f"(an absolute joint angle), e.g. {option} {mech.inputs[0]}=30")
        if name not in mech.inputs:
            raise InputError(f"{option} {item!r}: {name!r} is not an input joint; inputs are {', '.join(mech.inputs)}")
        try:
            deg = float(value)
        except ValueError:
            raise InputError(f"{option} {item!r}: expected a number of degrees, got {value!r}") from None
        if not math.isfinite(deg):
            raise InputError(f"{option} {item!r}: expected a finite number of degrees, got {value!r}")
        if absolute:
            deg = _absolute_offset(item, mech, name, deg, option)
        check_input_angle(item, deg, option)
        if name in out:
            raise InputError(f"{option} {item!r}: input {name!r} given twice")
        out[name] = deg if in_degrees else math.radians(deg)
    return out


def parse_input_ranges(
    items: list[str] | None,
    mech: Mechanism,
    option: str = "--input",
    in_degrees: bool = False,
    ascending: bool = False,
    max_steps: int = MAX_PATH_STEPS,
) -> dict[str, tuple[float, float, float]]:
    """Parse ``NAME=START:STOP:STEP`` (degrees) items, checking NAME is an input joint.

    Returns radians, or degrees where `in_degrees`. With `ascending`, START <= STOP and
    STEP > 0 are required (grids); otherwise STEP need only lead from START to STOP (paths).
    A range has at most `max_steps` steps (:data:`MAX_PATH_STEPS` for a path,
    :data:`MAX_RANGE_STEPS` for a sweep's grid).

    Raises
    ------
    InputError
    """
    out: dict[str, tuple[float, float, float]] = {}
    for item in items or []:
        name, sep, value, absolute = split_input(item)
        parts = value.split(":")
        if not sep or not name or len(parts) != 3:
            raise InputError(f"{option} {item!r}: expected NAME=START:STOP:STEP in degrees (offsets from the file's "
                             f"pose) or NAME@START:STOP:STEP (absolute joint angles), e.g. {mech.inputs[0]}=0:360:5")
        if name not in mech.inputs:
            raise InputError(f"{option} {item!r}: {name!r} is not an input joint; inputs are {', '.join(mech.inputs)}")
        try:
            start, stop, step = (float(p) for p in parts)
        except ValueError:
            raise InputError(f"{option} {item!r}: START, STOP and STEP must be numbers of degrees") from None
        if not all(math.isfinite(v) for v in (start, stop, step)):
            raise InputError(f"{option} {item!r}: START, STOP and STEP must be finite")
        if absolute:
            shift = _absolute_offset(item, mech, name, start, option) - start
            start, stop = start + shift, stop + shift
        check_input_angle(item, max(abs(start), abs(stop)), option)
        if ascending and (step <= 0 or stop < start):
            raise InputError(f"{option} {item!r}: expected START <= STOP and STEP > 0")
        if step == 0 or (stop - start) * step < 0:
            raise InputError(f"{option} {item!r}: STEP must be non-zero and lead from START to STOP")
        if abs((stop - start) / step) > max_steps:
            raise InputError(f"{option} {item!r}: more than {max_steps:,} steps")
        if name in out:
            raise InputError(f"{option} {item!r}: input {name!r} given twice")
        out[name] = (start, stop, step) if in_degrees else (math.radians(start), math.radians(stop), math.radians(step))
    return out


def print_json(obj: Any) -> None:
    """Print exactly one JSON object on stdout (no NaN: they become null)."""
    sys.stdout.write(json.dumps(_clean(obj), indent=2, allow_nan=False) + "\n")


def json_ready(obj: Any) -> Any:
    """`obj` as :func:`print_json` writes it (``--json``): NaN and infinities as None,
    tuples as lists, NumPy scalars as numbers."""
    return _clean(obj)


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and callable(obj.item):  # numpy scalar
        return _clean(obj.item())
    return obj
