"""Markdown output for the commands whose tables docs/benchmarks.md shows: ``bench/regen_docs.py`` pastes what
they print between a region's markers, so a table is rerun, never edited by hand."""

from __future__ import annotations

import datetime
import os
from collections.abc import Sequence
from pathlib import Path


def table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A Markdown table; each cell as ``str`` gives it (format numbers before), an empty one as ``| |``."""

    def line(cells: Sequence[object]) -> str:
        return "|" + "|".join(f" {cell} " if str(cell) else " " for cell in cells) + "|"

    return "\n".join([line(header), "|" + "---|" * len(header), *(line(row) for row in rows)])


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


class Machine:
    """Where and when a machine-dependent figure was measured: made before the run (the load it started under),
    written after it (the load the run itself added, over the last minute)."""

    def __init__(self) -> None:
        self.date = datetime.date.today().isoformat()
        self.load_before = os.getloadavg()[0]

    def line(self, torch_threads: int | None = None) -> str:
        threads = "" if torch_threads is None else f", {torch_threads} torch threads"
        return (
            f"Machine-dependent figures: {os.cpu_count()} CPUs ({_cpu_model()}){threads}, {self.date}, load "
            f"average (1 min) {self.load_before:.2f} before the run, {os.getloadavg()[0]:.2f} after."
        )
