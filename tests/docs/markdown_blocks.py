"""The fenced blocks of a Markdown file, and the markers that say what the docs test does with each.

- A block in ``sh``, ``console`` or ``python`` runs, unless the line above its fence (blank lines allowed)
  is ``<!-- not run: REASON -->``.
- ``<!-- output: MODE -->`` above a block right after a run block makes it that block's shown output,
  checked in MODE: ``exact``, ``numbers`` (every number free) or ``within P%`` (every number within P %,
  or 1e-3 absolute); in the last two a run of spaces counts as one, since a table's columns widen with its
  numbers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

RUN = ("sh", "console", "python")
_FENCE = re.compile(r"^(\s*)(`{3,}|~{3,})\s*([\w+-]*)")
_MARKER = re.compile(r"^<!--\s*(not run|output)\s*:\s*(.*?)\s*-->$")
_MODE = re.compile(r"^(exact|numbers|within (\d+(?:\.\d+)?)%)$")
_NUMBER = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


class MarkerError(ValueError):
    pass


@dataclass
class Block:
    path: Path
    line: int  # of the opening fence, from 1
    lang: str
    text: str
    not_run: str | None = None  # the reason
    output_mode: str | None = None  # this block is the shown output of the run block before it
    output: Block | None = None  # a run block's shown output

    @property
    def runs(self) -> bool:
        return self.lang in RUN and self.not_run is None

    @property
    def where(self) -> str:
        return f"{self.path.name}:{self.line}"

    def commands(self) -> str:
        """What runs: a console block's ``$ `` lines only (their continuation lines too)."""
        if self.lang != "console":
            return self.text
        out, going = [], False
        for line in self.text.splitlines():
            if line.startswith("$ "):
                out.append(line[2:])
                going = line.endswith("\\")
            elif going:
                out.append(line)
                going = line.endswith("\\")
        return "\n".join(out) + "\n"


def blocks(path: Path) -> list[Block]:
    """Every fenced block of ``path``, its markers read; MarkerError for a marker that says nothing."""
    lines = path.read_text().splitlines()
    found: list[Block] = []
    i = 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang, start = m.group(2), m.group(3), i
        end = next((j for j in range(i + 1, len(lines)) if lines[j].strip().startswith(fence)), len(lines))
        indent = len(m.group(1))
        body = "\n".join(line[indent:] for line in lines[i + 1 : end]) + "\n"
        block = Block(path, start + 1, lang, body)
        marker = _marker_above(lines, start)
        if marker is not None:
            kind, value = marker
            if kind == "not run":
                if not value:
                    raise MarkerError(f"{block.where}: 'not run' needs its reason")
                block.not_run = value
            else:
                if not _MODE.match(value):
                    raise MarkerError(f"{block.where}: output mode {value!r}: exact, numbers or 'within P%'")
                previous = found[-1] if found else None
                if previous is None or not previous.runs:
                    raise MarkerError(f"{block.where}: an output marker, but the block before it does not run")
                block.output_mode, previous.output = value, block
        found.append(block)
        i = end + 1
    return found


def _marker_above(lines: list[str], start: int) -> tuple[str, str] | None:
    j = start - 1
    while j >= 0 and not lines[j].strip():
        j -= 1
    m = _MARKER.match(lines[j].strip()) if j >= 0 else None
    return None if m is None else (m.group(1), m.group(2))


def matches(shown: str, printed: str, mode: str) -> str | None:
    """None where ``printed`` is ``shown`` in ``mode``; else what differs first."""
    a, b = (_lines(shown), _lines(printed))
    if mode == "exact":
        return None if a == b else _first_difference(a, b)
    text_a, text_b = [_free(x) for x in a], [_free(x) for x in b]
    if text_a != text_b:
        return _first_difference(a, b)
    if mode == "numbers":
        return None
    rel = float(mode.split()[1].rstrip("%")) / 100
    for la, lb in zip(a, b, strict=True):
        for x, y in zip(_NUMBER.findall(la), _NUMBER.findall(lb), strict=True):
            fx, fy = float(x), float(y)
            if abs(fx - fy) > max(1e-3, rel * abs(fx)):
                return f"{x} shown, {y} printed, in line {la!r} (printed {lb!r})"
    return None


def _free(line: str) -> str:
    """The line with its numbers out, and its runs of spaces as one (a table's columns widen with them)."""
    return re.sub(r" +", " ", _NUMBER.sub("#", line))


def _lines(text: str) -> list[str]:
    out = [line.rstrip() for line in text.strip("\n").splitlines()]
    return out


def _first_difference(a: list[str], b: list[str]) -> str:
    for k, (x, y) in enumerate(zip(a, b, strict=False)):
        if x != y:
            return f"line {k + 1}: shown {x!r}, printed {y!r}"
    return f"shown {len(a)} lines, printed {len(b)}"
