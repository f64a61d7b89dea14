"""The scenario's reference, from its pydantic models: the JSON Schema (`vdcsim schema`) and a
Markdown page of every key with its type, default and meaning (`vdcsim schema --markdown`)."""
from __future__ import annotations

import json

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


def _type_text(tp) -> str:
    text = str(tp).replace("typing.", "")
    for m in models_in(tp):
        text = text.replace(f"{m.__module__}.{m.__qualname__}", f"[{m.__name__}](#{m.__name__.lower()})")
    return (text.replace("<class '", "").replace("'>", "").replace("Annotated[", "[")
            .replace("NoneType", "None"))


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
            lines.append(f"| `{f.alias or name}` | {_type_text(f.annotation)} | {default} | "
                         f"{(f.description or '').replace('|', '/')} |")
        lines.append("")
    return "\n".join(lines).rstrip("\n")
