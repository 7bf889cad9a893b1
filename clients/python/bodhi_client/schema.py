"""The desc's knobs and ranges as the server describes them (`GET /api/v1/schema`), checked in the
client before a request is sent, with the server's own bounds and wording.

The server keeps one table of every knob and range (core/Knobs.h) and serves it; this module
keeps no copy of a bound or default, only how the desc's JSON is laid out.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from .errors import BodhiError

# Where the server's "camera.eye" range (each coordinate of a position) applies: every position
# of the desc is checked per coordinate against it (protocol/PROTOCOL.md, FrameDesc).
_POSITION_PATHS = ("camera.eye", "camera.target", "camera.up", "light.direction")
_COORDINATE_FIELD = "camera.eye"


def _num(v):
    """A bound as the server prints it: whole numbers in full, the rest shortest (%g)."""
    return "%.0f" % v if v == int(v) else "%g" % v


@dataclass(frozen=True)
class Range:
    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, v) -> bool:
        return ((v > self.lo) if self.lo_open else (v >= self.lo)) and \
               ((v < self.hi) if self.hi_open else (v <= self.hi))

    def __str__(self):
        return ("(" if self.lo_open else "[") + _num(self.lo) + ", " + _num(self.hi) + \
               (")" if self.hi_open else "]")


@dataclass(frozen=True)
class Knob:
    """One value of the desc: a quality knob ("quality.ssao_samples") or another field
    ("camera.fov_deg"). `type` is the JSON type: integer, number, boolean or string."""
    path: str
    type: str
    default: Any
    description: str
    flag: str = ""
    range: Optional[Range] = None
    values: Optional[tuple] = None

    @property
    def name(self):
        return self.path.rsplit(".", 1)[-1]

    def check(self, value, path=None):
        """Raises BodhiError (status None: nothing was sent) when the server would refuse
        `value`; the message is the one the server gives."""
        path = path or self.path
        if self.type == "boolean":
            if not isinstance(value, (bool, np.bool_)):
                _fail(path, "must be true or false")
        elif self.type == "string":
            if not isinstance(value, str):
                _fail(path, "must be a string")
            if self.values is not None and value not in self.values:
                _fail(path, "must be one of " + ", ".join(self.values))
        elif self.type == "integer":
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                _fail(path, "must be an integer")
            if self.range is not None and not self.range.contains(int(value)):
                _fail(path, f"must be an integer in {self.range}")
        else:
            if isinstance(value, (bool, np.bool_)) or \
                    not isinstance(value, (int, float, np.integer, np.floating)):
                _fail(path, "must be a number")
            # The server holds these as float: the check is made on the float, as it is there.
            with np.errstate(over="ignore"):  # 1e300 is no float: "must be a finite number"
                v = np.float32(value) if math.isfinite(float(value)) else float(value)
            if not math.isfinite(float(v)):
                _fail(path, "must be a finite number")
            r = self.range
            if r is not None:
                lo, hi = np.float32(r.lo), np.float32(r.hi)
                below = not (v > lo) if r.lo_open else not (v >= lo)
                above = not (v < hi) if r.hi_open else not (v <= hi)
                if below or above:
                    _fail(path, "must be in %s%g, %g%s" % ("(" if r.lo_open else "[",
                                                           float(lo), float(hi),
                                                           ")" if r.hi_open else "]"))


def _fail(path, message):
    raise BodhiError("invalid_field", message, path)


def _range(j):
    if j is None:
        return None
    return Range(float(j["min"]), float(j["max"]), bool(j.get("min_open", False)),
                 bool(j.get("max_open", False)))


class Schema:
    """`GET /api/v1/schema` as types: `quality` maps each knob's name to its Knob, `fields` each
    other field's path ("width", "camera.fov_deg", "camera.eye" for every position coordinate)."""

    def __init__(self, quality, fields, source=None):
        self.quality = quality
        self.fields = fields
        self.source = source  # the JSON it was built from

    @classmethod
    def from_json(cls, j):
        quality = {}
        for k in j["quality"]:
            quality[k["name"]] = Knob("quality." + k["name"], k["type"], k.get("default"),
                                      k.get("description", ""), k.get("flag", ""),
                                      _range(k.get("range")),
                                      tuple(k["values"]) if "values" in k else None)
        fields = {}
        for f in j["fields"]:
            fields[f["path"]] = Knob(f["path"], f["type"], f.get("default"),
                                     f.get("description", ""), f.get("flag", ""),
                                     _range(f.get("range")))
        return cls(quality, fields, j)

    def quality_defaults(self):
        """Every knob's default: {"shadow_map_size": 4096, ...}."""
        return {name: k.default for name, k in self.quality.items()}

    def __repr__(self):
        return f"Schema({len(self.quality)} quality knobs, {len(self.fields)} fields)"

    def describe(self):
        """The knobs as a text table (name, type, default, valid values, description)."""
        rows = []
        for k in list(self.fields.values()) + list(self.quality.values()):
            valid = str(k.range) if k.range else ", ".join(k.values or ("true", "false"))
            rows.append(f"{k.path:34} {k.type:8} {str(k.default):8} {valid:20} {k.description}")
        return "\n".join(rows)

    # --- checking a (partial) desc --------------------------------------------------------------

    def check(self, desc):
        """Checks every value of `desc` (a full or partial FrameDesc dict) that the schema
        describes; raises BodhiError with the server's field path and message for the first one
        the server would refuse. Keys the schema says nothing of are left to the server."""
        if not isinstance(desc, dict):
            _fail("", "must be an object")
        for key, value in desc.items():
            if key == "quality":
                self._check_quality(value)
            elif key in ("camera", "light", "point_lights"):
                if value is None and key == "camera":
                    continue
                if not isinstance(value, dict):
                    _fail(key, "must be an object")
                for sub, v in value.items():
                    self._check_field(f"{key}.{sub}", v)
            else:
                self._check_field(key, value)

    def _check_quality(self, value):
        if isinstance(value, str):
            if value != "auto":
                _fail("quality", 'must be an object or "auto"')
            return
        if not isinstance(value, dict):
            _fail("quality", 'must be an object or "auto"')
        for name, v in value.items():
            knob = self.quality.get(name)
            if knob is None:
                _fail("quality." + name, "unknown field")
            knob.check(v)

    def _check_field(self, path, value):
        if path in _POSITION_PATHS or path == "light.color":
            knob = self.fields.get(_COORDINATE_FIELD if path in _POSITION_PATHS else path)
            if isinstance(value, np.ndarray):
                value = value.tolist()
            if not isinstance(value, (list, tuple)) or len(value) != 3:
                _fail(path, "must be an array of 3 numbers")
            if knob is not None:
                for i, v in enumerate(value):
                    knob.check(v, f"{path}[{i}]")
            return
        knob = self.fields.get(path)
        if knob is not None:
            knob.check(value)
