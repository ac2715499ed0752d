"""Presets: JSON files of `obj.ocean_gerstner` fields, shipped and user-saved.

A preset file is {"name": ..., "description": ..., "settings": {field: value, ...}}; missing
fields keep their current values. A file is checked completely (types, property ranges, then
the core's own OceanParams validation) before any value is applied, so a bad file changes
nothing; PresetError names the file and the field.
"""

import json
import os
import pathlib
import tempfile
import types

import bpy

from .. import translate
from . import runtime
from .properties import PRESET_FIELDS, OceanSettings

SHIPPED_DIR = pathlib.Path(__file__).resolve().parent.parent / "presets"
FORMAT_KEYS = {"name", "description", "settings"}


class PresetError(ValueError):
    pass


def user_dir():
    """Where user presets go: the extension's user folder, or (when loaded as a plain package,
    e.g. from the CLI) Blender's user config folder. Never the add-on's own folder."""
    package = __package__.rpartition(".")[0]
    try:
        base = pathlib.Path(bpy.utils.extension_path_user(package, create=True))
    except (ValueError, KeyError):  # not installed as an extension
        config = bpy.utils.user_resource("CONFIG") or tempfile.gettempdir()
        base = pathlib.Path(config) / "ocean_gerstner"
    path = base / "presets"
    path.mkdir(parents=True, exist_ok=True)
    return path


def available():
    """{identifier: path} of every preset; user presets shadow shipped ones of the same name."""
    found = {p.stem: p for p in sorted(SHIPPED_DIR.glob("*.json"))}
    try:
        found.update({p.stem: p for p in sorted(user_dir().glob("*.json"))})
    except OSError:
        pass
    return found


def path_of(identifier):
    presets = available()
    if identifier not in presets:
        raise PresetError(f"unknown preset {identifier!r}; available: {', '.join(sorted(presets))}")
    return presets[identifier]


def _rna(name):
    return OceanSettings.bl_rna.properties[name]


def check_value(name, value, where):
    """The value as the property takes it, or PresetError naming field, value and range."""
    prop = _rna(name)
    kind = prop.type
    if kind == "ENUM":
        allowed = [item.identifier for item in prop.enum_items]
        text = str(value) if isinstance(value, int | str) and not isinstance(value, bool) else None
        if text not in allowed:
            raise PresetError(
                f"{where}: field {name!r} = {value!r} is not one of {', '.join(allowed)}"
            )
        return text
    if kind == "BOOLEAN":
        if not isinstance(value, bool):
            raise PresetError(f"{where}: field {name!r} = {value!r} must be true or false")
        return value
    size = prop.array_length
    items = value if size else [value]
    if not isinstance(items, list) or len(items) != max(size, 1):
        raise PresetError(f"{where}: field {name!r} = {value!r} must be a list of {size} numbers")
    for item in items:
        numeric = isinstance(item, int | float) and not isinstance(item, bool)
        if kind == "INT" and not isinstance(item, int):
            numeric = False
        if not numeric or not prop.hard_min <= item <= prop.hard_max:
            what = "an integer" if kind == "INT" else "a number"
            raise PresetError(
                f"{where}: field {name!r} = {value!r} must be {what} in "
                f"[{prop.hard_min:g}, {prop.hard_max:g}]"
            )
    return value


def load(path, base_values=None):
    """Validated settings of the preset file at `path`, merged over `base_values` (defaults
    when None). Raises PresetError naming the file and the offending field."""
    path = pathlib.Path(path)
    where = f"preset file {str(path)!r}"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise PresetError(f"{where}: cannot be read as JSON: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("settings"), dict):
        raise PresetError(f'{where}: must be an object with a "settings" object')
    extra = sorted(set(data) - FORMAT_KEYS)
    if extra:
        raise PresetError(f"{where}: unknown key(s) {', '.join(extra)}")
    unknown = sorted(set(data["settings"]) - set(PRESET_FIELDS))
    if unknown:
        raise PresetError(f"{where}: unknown field(s) {', '.join(unknown)}")
    values = dict(base_values if base_values is not None else default_values())
    for name, value in data["settings"].items():
        values[name] = check_value(name, value, where)
    try:
        validate(values)
    except ValueError as exc:
        raise PresetError(f"{where}: {exc}") from exc
    return values


def validate(values):
    """ValueError (the core's, naming the field) unless the settings `values` make a valid
    ocean for the viewport and the render."""
    namespace = types.SimpleNamespace(**values)
    model = translate.model_of(namespace)
    for render in (False, True):
        translate.ocean_params(namespace, render=render)
        if model.options:  # the model's own settings are checked where it reads them
            translate.engine_detail(namespace, render=render)


def settings_values(settings):
    """The preset fields of `settings` as plain Python values (vectors as lists)."""
    out = {}
    for name in PRESET_FIELDS:
        value = getattr(settings, name)
        is_vector = hasattr(value, "__len__") and not isinstance(value, str)
        out[name] = list(value) if is_vector else value
    return out


def describe(path):
    """The description of a valid preset file (PresetError if it is not valid)."""
    load(path)
    return json.loads(pathlib.Path(path).read_text(encoding="utf-8")).get("description", "")


def default_values():
    return {name: _default(_rna(name)) for name in PRESET_FIELDS}


def _default(prop):
    if prop.type == "ENUM":
        return prop.default
    if getattr(prop, "array_length", 0):
        return list(prop.default_array)
    return prop.default


def apply_values(settings, values):
    """Set every preset field of `settings` (already validated values); one update at the end."""
    with runtime.suspended():
        for name in PRESET_FIELDS:
            if name in values:
                setattr(settings, name, values[name])


def apply(settings, identifier):
    """Apply the named preset to `settings`; on error nothing is changed."""
    values = load(path_of(identifier), settings_values(settings))
    apply_values(settings, values)
    settings.preset = identifier
    return values


def save(settings, identifier, description=""):
    """Write `settings` as a user preset (atomically) and return its path."""
    if not identifier or not all(c.isalnum() or c in "_-" for c in identifier):
        raise PresetError(f"preset name {identifier!r} must be non-empty letters, digits, _ or -")
    path = user_dir() / f"{identifier}.json"
    doc = {"name": identifier, "description": description, "settings": settings_values(settings)}
    fd, tmp = tempfile.mkstemp(prefix=f".{identifier}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            json.dump(doc, f, indent=2)
            f.write("\n")
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise
    return path
