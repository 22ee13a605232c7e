"""Check a SpiNNaker bundle from rankorder's side: the schema and limits its script applies, nothing run from it.

``check_bundle(path)`` reads the bundle's data files with rankorder's own copy of the schema (schema.py, the
code the export writes into ``run_spinnaker.py``) and sPyNNaker's ranges (limits.SPYNNAKER_RANGES); it never
imports or executes a file of the bundle, and refuses a symlink anywhere in the files it reads. The script must
be the one this rankorder writes (so its limits and checks are these).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from rankorder.deploy.spinnaker import SCRIPT, limits, schema, script_text
from rankorder.errors import RankorderError


def check_bundle(path: str | os.PathLike, max_steps: int = schema.DEFAULT_MAX_STEPS) -> None:
    """Raise :class:`RankorderError` (one line naming the bundle, the file, the field and the value) unless the
    SpiNNaker bundle at ``path`` would pass its own script's checks, a run of every trial within ``max_steps``
    steps a trial and the memory budget included."""
    where = f"spinnaker bundle {str(path)!r}"
    try:
        file_stat = os.lstat(path)
    except OSError as e:
        raise RankorderError(f"{where}: cannot be read ({e.strerror})") from None
    if stat.S_ISLNK(file_stat.st_mode):
        raise RankorderError(f"{where}: is a symlink; give the bundle's own folder")
    if not stat.S_ISDIR(file_stat.st_mode):
        raise RankorderError(f"{where}: not a folder")
    root = str(Path(path).resolve())
    try:
        script = schema.bundle_file(root, SCRIPT)
        with open(script, "rb") as f:
            text = f.read(schema.MAX_FILE_BYTES + 1)
        if text != script_text().encode("utf-8"):
            raise schema.DataError(f"{SCRIPT}: not the script this rankorder writes (its limits or checks may "
                                   f"differ); export the network again")
        net, stim, size = schema.load(root, limits.SPYNNAKER_RANGES)
        schema.check_cost(schema.estimate(net, stim, len(stim["trials"]), size), max_steps)
    except schema.DataError as e:
        raise RankorderError(f"{where}: {e}") from None
