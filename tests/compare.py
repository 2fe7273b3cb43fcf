"""One comparison of two JSON values for the tests: the same structure (keys, lengths),
equal strings, booleans, integers and nulls, and numbers within a tolerance."""

from __future__ import annotations

from typing import Any


def same_json(new: Any, old: Any, where: str, tol: float) -> None:
    """Assert `new` equals `old`, numbers within ``tol * max(1, |old|)``; `where` names
    the place in messages (extended with the keys and indices walked)."""
    if isinstance(old, dict):
        assert isinstance(new, dict), where
        assert sorted(new) == sorted(old), f"{where}: keys {sorted(new)} != {sorted(old)}"
        for key in old:
            same_json(new[key], old[key], f"{where}.{key}", tol)
    elif isinstance(old, list):
        assert isinstance(new, list) and len(new) == len(old), where
        for k, (a, b) in enumerate(zip(new, old)):
            same_json(a, b, f"{where}[{k}]", tol)
    elif isinstance(old, float) and not isinstance(old, bool):
        assert isinstance(new, (int, float)) and not isinstance(new, bool), where
        assert abs(new - old) <= tol * max(1.0, abs(old)), f"{where}: {new!r} != {old!r}"
    else:
        assert new == old, f"{where}: {new!r} != {old!r}"
