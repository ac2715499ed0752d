"""An object's own animation as functions of the frame, read from its F-curves: never from the
values the add-on writes (floating poses go to the delta transform) and never through frame_set,
so any frame's answer is the same in any order, inside handlers too."""

import numpy as np
from bpy_extras import anim_utils

CHANNELS = (("location", 0), ("location", 1), ("location", 2))
CHANNELS += (("rotation_euler", 0), ("rotation_euler", 1), ("rotation_euler", 2))


def _fcurves(obj):
    data = obj.animation_data
    if data is None or data.action is None:
        return ()
    # Blender 4.4+ keeps F-curves in the assigned slot's channelbag; 4.2 on the action.
    assigned = getattr(anim_utils, "animdata_get_channelbag_for_assigned_slot", None)
    if assigned is None:
        return tuple(data.action.fcurves)
    bag = assigned(data)
    return () if bag is None else tuple(bag.fcurves)


# A frame change reads each object's F-curves once: the floating handler (frame_change_pre)
# opens it, the updater's (frame_change_post) closes it, and the floating pose and the wake of
# that frame share one Track. Blender only evaluates the depsgraph between the two; outside a
# frame change every call reads the F-curves anew.
_frame_tracks = None  # {session_uid: Track} while a frame change runs


def begin_frame():
    global _frame_tracks
    _frame_tracks = {}


def end_frame():
    global _frame_tracks
    _frame_tracks = None


def track(obj):
    """Track(obj), read once per object during a frame change."""
    if _frame_tracks is None:
        return Track(obj)
    found = _frame_tracks.get(obj.session_uid)
    if found is None:
        found = _frame_tracks[obj.session_uid] = Track(obj)
    return found


class Track:
    """The object's location and XYZ Euler rotation at any (sub)frame: each channel from its
    F-curve if it has one, else the value it holds."""

    def __init__(self, obj):
        curves = {(fc.data_path, fc.array_index): fc for fc in _fcurves(obj) if not fc.mute}
        self._curves = [curves.get(c) for c in CHANNELS]
        self._static = [getattr(obj, path)[i] for path, i in CHANNELS]
        self._signature = None

    def values(self, frame):
        """(location (3,), rotation (3,)) at `frame`."""
        v = [
            s if c is None else c.evaluate(frame)
            for c, s in zip(self._curves, self._static, strict=True)
        ]
        return np.array(v[:3]), np.array(v[3:])

    def signature(self):
        """Bytes that change whenever the motion may: the static values and every animated
        channel's keys, handles, interpolation and extrapolation (read once per Track)."""
        if self._signature is None:
            self._signature = self._read_signature()
        return self._signature

    def _read_signature(self):
        held = [s for c, s in zip(self._curves, self._static, strict=True) if c is None]
        parts = [np.array(held).tobytes()]  # an animated channel holds its current value
        for fc in self._curves:
            if fc is None:
                parts.append(b"-")
                continue
            points = fc.keyframe_points
            n = len(points)
            keys = np.empty(7 * n)  # co, handles (2 floats each), interpolation (as an int)
            for i, prop in enumerate(("co", "handle_left", "handle_right")):
                points.foreach_get(prop, keys[2 * i * n : 2 * (i + 1) * n])
            kinds = np.empty(n, np.int32)
            points.foreach_get("interpolation", kinds)  # the enum's index: no loop over keys
            keys[6 * n :] = kinds
            parts += [keys.tobytes(), fc.extrapolation.encode()]
            parts.append(str(len(fc.modifiers)).encode())
        return b"|".join(parts)


def fps(scene):
    return scene.render.fps / scene.render.fps_base


def rotation_z(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
