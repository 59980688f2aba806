"""A dataset run reported: a table for a person (per video: frames, share with a hand, frames/s, status;
then the totals) and one JSON object for a program."""

from __future__ import annotations

from handretarget.dataset.run import DatasetRun

HEADER = ("video", "frames", "hand", "frames/s", "tries", "status")


def _rate(frames: int, seconds: float | None) -> str:
    return f"{frames / seconds:.1f}" if seconds and frames else "-"


def _share(part: int, whole: int) -> str:
    return f"{part / whole:.0%}" if whole else "-"


def table(run: DatasetRun, wall_s: float) -> str:
    rows = [HEADER]
    for v in run.videos:
        status = v["status"] if v["status"] != "failed" else f"failed: {v['error']}"
        rows.append((v["name"], str(v["frames"] or "-"), _share(v["detected"], v["frames"]),
                     _rate(v["frames"], v["seconds"]), str(v["attempts"]), status))  # fmt: skip
    t = totals(run, wall_s)
    rows.append(("total", str(t["frames"]), _share(t["detected"], t["frames"]), _rate(t["frames_run"], wall_s), "",
                 f"{t['done']} done, {t['skipped']} skipped, {t['failed']} failed"))  # fmt: skip
    widths = [max(len(r[i]) for r in rows) for i in range(len(HEADER) - 1)]  # the status runs on, unpadded

    def line(r: tuple[str, ...]) -> str:
        cells = [r[0].ljust(widths[0]), *(c.rjust(w) for c, w in zip(r[1:-1], widths[1:], strict=True)), r[-1]]
        return "  ".join(cells)

    rule = "  ".join("-" * w for w in widths) + "  ------"
    lines = [line(rows[0]), rule, *map(line, rows[1:-1]), rule, line(rows[-1])]
    return "\n".join(line.rstrip() for line in lines)


def totals(run: DatasetRun, wall_s: float) -> dict:
    """Frames over every video with an output; ``frames_run``: those processed by this run."""
    count = {s: sum(v["status"] == s for v in run.videos) for s in ("done", "skipped", "failed")}
    have = [v for v in run.videos if v["status"] != "failed"]
    frames_run = sum(v["frames"] for v in run.videos if v["status"] == "done")
    return {"videos": len(run.videos), **count, "frames": sum(v["frames"] for v in have),
            "detected": sum(v["detected"] for v in have), "retargeted": sum(v["retargeted"] for v in have),
            "frames_run": frames_run}  # fmt: skip


def json_summary(run: DatasetRun, wall_s: float, **context) -> dict:
    t = totals(run, wall_s)
    return {
        **context,
        **t,
        "wall_s": round(wall_s, 3),
        "frames_per_s": round(t["frames_run"] / wall_s, 2) if wall_s > 0 and t["frames_run"] else None,
        "failures": [{"video": v["video"], "error": v["error"], "attempts": v["attempts"]} for v in run.failed],
        "removed_partials": run.removed,
        "dataset": run.dataset,
        "videos_detail": [{k: v[k] for k in ("name", "video", "output", "status", "frames", "detected",
                                             "retargeted", "seconds", "attempts")} for v in run.videos],  # fmt: skip
    }
