"""The scenario's reference, from its pydantic models: the JSON Schema (`vdcsim schema`) and a
Markdown page of every key with its type, default and meaning (`vdcsim schema --markdown`)."""
from __future__ import annotations

import json
import types
import typing

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

from controllers.description.yamlio import models_in

JSON_SCHEMA = "https://json-schema.org/draft/2020-12/schema"


def all_models(root: type[BaseModel]) -> list[type[BaseModel]]:
    """root and every model below it, each once, in the order they are met."""
    out: list[type[BaseModel]] = []

    def walk(m):
        if m in out:
            return
        out.append(m)
        for f in m.model_fields.values():
            for sub in models_in(f.annotation):
                walk(sub)

    walk(root)
    return out


def json_schema(root: type[BaseModel]) -> str:
    schema = {"$schema": JSON_SCHEMA, **root.model_json_schema(by_alias=True)}
    return json.dumps(schema, indent=2, ensure_ascii=False)


_BOUNDS = {"gt": ">", "ge": "≥", "lt": "<", "le": "≤"}


def _limits(metadata) -> str:
    """Annotated's constraints as a reader says them: ` (> 0)`, ` (3 items)`; empty where none."""
    limits, length = [], {}
    for meta in metadata:
        for m in getattr(meta, "metadata", [meta]):  # a Field(...) holds its constraints in .metadata
            limits += [f"{sign} {getattr(m, k):g}" for k, sign in _BOUNDS.items() if getattr(m, k, None) is not None]
            length.update({k: getattr(m, k) for k in ("min_length", "max_length") if getattr(m, k, None) is not None})
    if length:
        lo, hi = length.get("min_length", 0), length.get("max_length")
        limits.append(f"{lo} items" if lo == hi else f"{lo}–{'…' if hi is None else hi} items")
    return f" ({', '.join(limits)})" if limits else ""


def _type_text(tp) -> str:
    """A field's type as a reader says it: `float > 0`, `float or list of float`, `one of 'a', 'b'`,
    a model as a link to its section."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return f"[{tp.__name__}](#{tp.__name__.lower()})"
    if origin is typing.Annotated:
        return _type_text(args[0]) + _limits(args[1:])
    if origin in (typing.Union, types.UnionType):
        return " or ".join("none" if a is type(None) else _type_text(a) for a in args)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args) if len(args) > 1 else repr(args[0])
    if origin is list:
        return f"list of {_type_text(args[0])}"
    if origin is dict:
        return f"mapping {_type_text(args[0])} → {_type_text(args[1])}"
    return "any" if tp is typing.Any else getattr(tp, "__name__", str(tp))


def markdown(root: type[BaseModel]) -> str:
    lines = [f"# {root.__name__} reference", "",
             "Generated from the models by `vdcsim schema --markdown`. Units are SI; a key written",
             "`a.b` in `--set` is the key `b` of the section `a`.", ""]
    for m in all_models(root):
        lines += [f"## {m.__name__}", ""]
        doc = (m.__doc__ or "").strip()
        if doc and not doc.startswith(("!!!", "Usage docs")):
            lines += [" ".join(doc.split()), ""]
        lines += ["| key | type | default | meaning |", "|---|---|---|---|"]
        for name, f in m.model_fields.items():
            default = "required" if f.default is PydanticUndefined and f.default_factory is None else (
                "(empty)" if f.default_factory is not None else f"`{f.default!r}`" if not isinstance(
                    f.default, BaseModel) else "(defaults)")
            lines.append(f"| `{f.alias or name}` | {_type_text(f.annotation)}{_limits(f.metadata)} | {default} | "
                         f"{(f.description or '').replace('|', '/')} |")
        lines.append("")
    return "\n".join(lines).rstrip("\n")
