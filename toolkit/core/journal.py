"""The journal of a resumable command: what it was asked (``job.json``) and the parts it
finished (``parts/<name>.json``), in a folder inside its output folder, until it ends.

A run writes each item's files, then its part; a killed run leaves its journal, and the same
command with ``--resume`` reads it back (`open_journal`) to make only what is missing. A
resume with other arguments is refused, naming them. Used by ``convert`` / ``augment`` and
``synth``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from semgrasp.core.atomic import atomic_write_json, remove_stale_temporaries
from semgrasp.core.errors import SemgraspError
from semgrasp.core.ownership import occupied


def open_journal(
    folder: Path, name: str, job: dict[str, Any], *, resume: bool, what: str, command: str
) -> dict[str, Any]:
    """Start ``folder/name`` (a folder claimed by `output_folder`: empty, or cleared of what
    semgrasp wrote) with `job`, or with `resume` read it: {part name: its JSON} of the parts
    done (an unreadable part is deleted: that item is made again). `what` (``conversion``)
    and `command` (``convert``) name the run in the errors."""
    journal = folder / name
    done: dict[str, Any] = {}
    if resume and occupied(folder):
        try:
            previous = json.loads((journal / "job.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise SemgraspError(
                f"{folder} holds no interrupted {what} to resume (no {name}/job.json; it "
                f"finished or was not made by semgrasp {command}); use --overwrite to replace it"
            ) from None
        changed = sorted(k for k in job.keys() | previous.keys() if previous.get(k) != job.get(k))
        if changed:
            raise SemgraspError(
                f"cannot resume {folder}: the interrupted run differs in {', '.join(changed)}; "
                "use the same arguments, or --overwrite to start again"
            )
        remove_stale_temporaries(folder)
        for part_file in sorted((journal / "parts").glob("*.json")):
            try:
                done[part_file.stem] = json.loads(part_file.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                part_file.unlink()
        return done
    (journal / "parts").mkdir(parents=True, exist_ok=True)
    atomic_write_json(journal / "job.json", job)
    return done
