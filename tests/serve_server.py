"""A ``spherikin serve`` in a child process for the tests: started on a free port, its
URL read from its first line, stopped at the end; JSON requests with the standard library."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

CODE = "import sys; from spherikin.cli import main; sys.exit(main(sys.argv[1:]))"


@contextmanager
def server(*args: str) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    """``spherikin serve ARGS --port 0``: (its URL, the process)."""
    proc = subprocess.Popen([sys.executable, "-c", CODE, "serve", *args, "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        found = re.search(r"http://\S+/", line)
        if found is None:
            proc.kill()
            raise AssertionError(f"no URL from spherikin serve: {line!r} {proc.communicate()[1]!r}")
        yield found.group(0), proc
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def post(url: str, path: str, body: Any = None, raw: bytes | None = None) -> tuple[int, Any]:
    """POST `body` as JSON (or the bytes `raw`): (status, decoded JSON answer)."""
    data = raw if raw is not None else json.dumps(body).encode()
    req = urllib.request.Request(url.rstrip("/") + path, data=data, method="POST",
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=300) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def get(url: str, path: str) -> tuple[int, bytes]:
    with urllib.request.urlopen(url.rstrip("/") + path, timeout=300) as r:
        return r.status, r.read()
