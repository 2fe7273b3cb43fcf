"""The text of a mechanism file, in the built-ins' layout."""

from __future__ import annotations

from typing import Any


def dump_text(data: dict[str, Any], suffix: str = ".yaml") -> str:
    """The text of a mechanism file: JSON for ``.json``, else YAML in the built-ins' layout.

    Floats are written with ``repr`` (the shortest text that reads back to the same
    float), so a file written and loaded again gives the same axes.

    Returns
    -------
    str
    """
    import json

    if suffix.lower() == ".json":
        return json.dumps(data, indent=2) + "\n"

    def scalar(v: Any) -> str:
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, int):
            return str(v)
        return json.dumps(v)  # a quoted string is valid YAML

    def flow(v: Any) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k}: {flow(x)}" for k, x in v.items()) + "}"
        if isinstance(v, list):
            return "[" + ", ".join(flow(x) for x in v) + "]"
        return scalar(v)

    lines = [f"spherikin: {data['spherikin']}"]
    if data.get("name"):
        lines.append(f"name: {scalar(data['name'])}")
    if data.get("description"):
        lines.append("description: |")
        lines.extend("  " + line for line in _wrap(data["description"].strip()))
    lines.append(f"frame: {scalar(data['frame'])}")
    lines.append(f"links: {flow(data['links'])}")
    lines.append("joints:")
    lines.extend(f"  - {flow(j)}" for j in data["joints"])
    lines.append("inputs:")
    lines.extend(f"  - {flow(i)}" for i in data["inputs"])
    lines.append(f"output: {flow(data['output'])}")
    return "\n".join(lines) + "\n"


def _wrap(text: str, width: int = 90) -> list[str]:
    """Lines of `text`, its own line breaks (and blank lines) kept; only lines longer than
    `width` are wrapped, so a description read from a file is written back unchanged."""
    import textwrap

    return [part for line in text.split("\n") for part in (textwrap.wrap(line, width) or [""])]
