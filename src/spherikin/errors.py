"""Exceptions of spherikin: one root, specific subclasses, with structured fields.

The bad-input errors also subclass :class:`ValueError`. Every error carries what went
wrong as fields (which argument, which item of it, what value, why), so that a caller
can word it for its own users: the command line turns ``argument`` into a flag name
(:mod:`spherikin.cli`), the library's own message names the Python argument.
"""

from __future__ import annotations

from typing import Any

#: ``value`` of an :class:`InputError` that names no value.
NO_VALUE: Any = None


class SpherikinError(Exception):
    """Root of every error spherikin raises on purpose."""


class SpecError(SpherikinError, ValueError):
    """A mechanism file or specification is invalid.

    Attributes
    ----------
    source : str or None
        The file (or built-in name) that was read.
    path : str
        Field path inside the file, e.g. ``joints[2].axis``; empty for the whole file.
    reason : str
        What was expected and what was found.
    """

    def __init__(self, reason: str, path: str = "", source: str | None = None) -> None:
        self.reason = reason
        self.path = path
        self.source = source
        super().__init__(self._message())

    def _message(self) -> str:
        where = self.source or "<mechanism>"
        if self.path:
            where += f": {self.path}"
        return f"{where}: {self.reason}"

    def __reduce__(self) -> tuple[type[SpecError], tuple[str, str, str | None]]:
        # pickled (e.g. from a worker process) it keeps its message
        return (type(self), (self.reason, self.path, self.source))

    def with_source(self, source: str) -> SpecError:
        """The same error, naming the file it came from."""
        return SpecError(self.reason, self.path, source)


class GeometryError(SpherikinError, ValueError):
    """Geometric input is invalid (a zero vector, a wrong shape)."""


class InputError(SpherikinError, ValueError):
    """An argument of a library call is invalid.

    Parameters
    ----------
    reason : str
        What was expected and what was got, in words that name no command-line flag.
    argument : str or None
        The argument at fault, by its Python name (``"branch"``, ``"ranges"``,
        ``"parameters"``, ``"out"``, ``"tol"``, a family's dimension ``"crank"``, ...).
    key : str or None
        Which item of it (an input's or a joint's name), where the argument is a mapping
        or a list.
    value : object, optional
        The value given, where the message quotes it (``repr`` is shown).

    Examples
    --------
    >>> str(InputError("expected a mode from 0 to 1, got 5", "branch"))
    'branch: expected a mode from 0 to 1, got 5'
    >>> str(InputError("not an input joint", "ranges", key="Q"))
    "ranges['Q']: not an input joint"
    """

    def __init__(self, reason: str, argument: str | None = None, *, key: str | None = None,
                 value: Any = NO_VALUE) -> None:
        self.reason = reason
        self.argument = argument
        self.key = key
        self.value = value
        super().__init__(self._message())

    def _message(self) -> str:
        where = self.argument or ""
        if self.key is not None:
            where += f"[{self.key!r}]"
        if self.value is not NO_VALUE:
            where += f" {self.value!r}" if where else repr(self.value)
        return f"{where}: {self.reason}" if where else self.reason

    def __reduce__(self) -> Any:
        return (_rebuild_input_error, (type(self), self.reason, self.argument, self.key, self.value))


def _rebuild_input_error(cls: type[InputError], reason: str, argument: str | None, key: str | None,
                         value: Any) -> InputError:
    return cls(reason, argument, key=key, value=value)


class UnknownNameError(InputError, KeyError):
    """A name that is not among those known (a link, a joint): an :class:`InputError`,
    and a :class:`KeyError` for code that looks names up."""

    __str__ = BaseException.__str__  # the message, not KeyError's repr of it


class AssemblyError(SpherikinError):
    """The mechanism cannot be assembled for the requested inputs."""


class SpecWarning(UserWarning):
    """A mechanism file is valid but nearly degenerate (axes that coincide, a zero arc, an
    axis far from unit length); the message names the joints (:mod:`spherikin.checks`)."""
