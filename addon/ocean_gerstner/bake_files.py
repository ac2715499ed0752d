"""The files of a bake, without bpy (bake worker processes use it too): their names, the
temporary names every file is written under before it is renamed into place, and the clean-up
of temporaries that killed processes left behind."""

import os
import pathlib
import socket

_TMP_SUFFIX = ".partial-"


class BakeError(ValueError):
    """A bake or a baked playback that cannot go on; the message names the file or setting."""


def field_file(field, frame, cascade=0):
    return f"{field}_c{cascade}_{frame:04d}.exr"


DETAIL = "detail"  # FFT Cascades' detail image (blender/cascade_bake.py)


def frame_entries(layout):
    """(field, cascade index, pixels per side) of each file of one baked frame, in writing order
    (bake_frames.py): every field of every cascade, then the detail image where the sea has one.
    `layout`: a bake manifest, or its "fields", "cascades" and "detail" alone."""
    files = [
        (field, c["index"], c["resolution"])
        for c in layout["cascades"]
        for field in layout["fields"]
    ]
    detail = layout.get("detail")
    if detail:
        files.append((DETAIL, 0, detail["resolution"]))
    return files


def frame_files(entries, frame):
    """The file names of one baked frame: one per (field, cascade index) of `entries`."""
    return [field_file(field, frame, c) for field, c in entries]


def missing_frames(out, entries, frames):
    """The frames of `frames` that lack the file of one of `entries` ((field, cascade index))
    in the folder `out`."""
    names = set(os.listdir(out))
    return [f for f in frames if not names.issuperset(frame_files(entries, f))]


def temporary(path):
    """A hidden name beside `path` for this process, not ending in .exr or .json: nothing that
    reads the bake ever takes a half-written file for a frame."""
    path = pathlib.Path(path)
    return path.with_name(f".{path.name}{_tmp_suffix()}{os.getpid()}")


def _tmp_suffix():
    return f"{_TMP_SUFFIX}{socket.gethostname()}-"


def remove_orphans(folder):
    """Delete temporary files of this host's bake processes that no longer run (a killed
    bake); other hosts' (a farm's shared folder) are theirs to finish."""
    suffix = _tmp_suffix()
    for tmp in pathlib.Path(folder).glob(f".*{suffix}*"):
        pid = tmp.name.rpartition(suffix)[2]
        if pid.isdigit() and not alive(int(pid)):
            tmp.unlink(missing_ok=True)


def alive(pid):
    """Whether process `pid` runs (a killed worker stays a zombie until it is reaped: dead)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().rpartition(")")[2].split()[0] not in ("Z", "X")
    except OSError:  # no /proc (not Linux), or it just ended
        return True


def atomic_write_text(path, text):
    tmp = temporary(path)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
