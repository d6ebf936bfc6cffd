"""The message for a scenario file that does not validate: one line naming the key, the value
and what is allowed (``key: what (got value); allowed: ...``), from pydantic's errors.

pydantic reports every failed member of a union; :func:`describe` picks the most specific error,
drops the union-member tags from its location (:func:`_clean`), lists the keys allowed where an
unknown key stands, with the closest one (:func:`_allowed_keys`), and the end-condition types
where ``type`` is unknown (from :data:`cosim.io.schema.END_SPECS`).
"""

from __future__ import annotations

import difflib
import typing
from typing import Any

from pydantic import BaseModel, ValidationError

from cosim.io.schema import END_SPECS, ScenarioSpec


def describe(err: ValidationError, data) -> str:
    """The most specific validation error, as 'key: what (got value); allowed: ...'."""
    errors = err.errors()
    e = max(errors, key=lambda x: (len(_clean(x["loc"])), x["type"] == "extra_forbidden"))
    loc = e["loc"]
    key = _key(loc)
    if e["type"] == "extra_forbidden":
        allowed = _allowed_keys(_clean(loc)[:-1], data)
        hint = difflib.get_close_matches(str(loc[-1]), allowed, n=1)
        msg = f"{key}: unknown key"
        if hint:
            msg += f" (did you mean {hint[0]!r}?)"
        return msg + f"; allowed keys here: {', '.join(allowed)}"
    if e["type"] == "missing":
        return f"{key}: missing value"
    if e["type"] in ("union_tag_invalid", "union_tag_not_found"):
        inp = e["input"].get("type") if isinstance(e["input"], dict) else e["input"]
        return (f"{key}.type: unknown or missing end-condition type (got {inp!r}); allowed: "
                + ", ".join(END_SPECS))
    msg = e["msg"]
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    inp = e.get("input")
    shown = "" if isinstance(inp, (dict, list)) or "(got" in msg else f" (got {inp!r})"
    return f"{key}: {msg}{shown}"


def _clean(loc) -> tuple:
    """The location without the union-member tags that pydantic inserts."""
    out = []
    for part in loc:
        if isinstance(part, str) and ("[" in part or part in _UNION_TAGS):
            continue
        if part in END_SPECS and out and (out[-1] in ("inlet", "outlet")
                                          or (len(out) >= 2 and out[-2] == "nodes")):
            continue
        out.append(part)
    return tuple(out)


_UNION_TAGS = {"float", "str", "int", "bool", "TableWaveform", "GaussianWaveform",
               "PaperCycleWaveform", "LinkSpec"}


def _key(loc) -> str:
    out = ""
    for part in _clean(loc):
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + str(part)
    return out


def _allowed_keys(loc, data) -> list[str]:
    model: Any = ScenarioSpec
    node = data
    for part in loc:
        if isinstance(part, int):
            node = node[part] if isinstance(node, list) and part < len(node) else None
            continue
        fields = getattr(model, "model_fields", {})
        if part in fields:
            ann = fields[part].annotation
            node = node.get(part) if isinstance(node, dict) else None
            model = _model_of(ann, node)
        else:
            # a discriminated-union tag in the location (e.g. 'rcr'): pick that member
            model = END_SPECS.get(part, model)
    return list(getattr(model, "model_fields", {}).keys())


def _model_of(ann, node):
    args = typing.get_args(ann)
    origin = typing.get_origin(ann)
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    if origin is list and args:
        return _model_of(args[0], None)
    if origin is typing.Annotated:
        return _model_of(args[0], node)
    for a in args:
        m = _model_of(a, node)
        if m is not None and isinstance(node, dict) and "type" in node:
            return END_SPECS.get(node["type"], m)
        if m is not None:
            return m
    return None
