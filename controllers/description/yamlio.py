"""YAML input with line numbers, and user-facing errors that name the file, line and key.

Every problem in a document is reported at once: a YAML syntax error, a duplicate key, or each
failed pydantic check, as ``file:line: key.path: reason``.
"""
from __future__ import annotations

import copy
import difflib
import os
import re
import stat
import typing
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import yaml
from yaml.nodes import MappingNode, ScalarNode, SequenceNode

from .problems import InputError, Problem  # noqa: F401 - every reader of a YAML raises them

MAX_NODES = 200_000  # a larger document (e.g. an alias bomb) is refused, not expanded
MAX_DEPTH = 64
MAX_BYTES = 1 << 20  # of a YAML input file: a scenario with its robot inline is a few kB
MAX_VALUE_CHARS = 1 << 16  # of a value given on the command line

M = TypeVar("M", bound=pydantic.BaseModel)
Path_ = tuple[str | int, ...]


def key_path(loc: Path_) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml parses ~10× faster where built
    pass


# YAML 1.2 floats: PyYAML (YAML 1.1) reads 1e4 and 1.3e4 as strings, a trap for every user.
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."),
)


def _expanded(node, memo: dict, depth: int = 0) -> int:
    """The nodes a composed document has with its aliases and merge keys expanded, counted on its
    graph (each node once, memo by identity: linear in the text) before anything is expanded — a
    few hundred bytes of nested `<<` merges or aliases would otherwise expand to gigabytes first."""
    if id(node) in memo:
        return memo[id(node)]
    if depth > MAX_DEPTH:
        raise _TooLarge(f"nested deeper than {MAX_DEPTH} levels")
    memo[id(node)] = MAX_NODES + 1  # an alias inside itself: too large
    if isinstance(node, MappingNode):
        total = 1 + sum(_expanded(k, memo, depth + 1) + _expanded(v, memo, depth + 1) for k, v in node.value)
    elif isinstance(node, SequenceNode):
        total = 1 + sum(_expanded(v, memo, depth + 1) for v in node.value)
    else:
        total = 1
    memo[id(node)] = min(total, MAX_NODES + 1)
    return memo[id(node)]


def _checked(node):
    """node, if its expansion stays within MAX_NODES (else _TooLarge)."""
    if node is not None and _expanded(node, {}) > MAX_NODES:
        raise _TooLarge(f"more than {MAX_NODES} YAML nodes (aliases and merge keys expanded); refusing to expand")
    return node


def _build(loader: _Loader, node, path: Path_, lines: dict[Path_, int], counter: list[int]) -> Any:
    counter[0] += 1
    if counter[0] > MAX_NODES:
        raise _TooLarge(f"more than {MAX_NODES} YAML nodes (aliases expanded); refusing to expand")
    if len(path) > MAX_DEPTH:
        raise _TooLarge(f"nested deeper than {MAX_DEPTH} levels")
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, MappingNode):
        n_explicit = sum(k.tag != "tag:yaml.org,2002:merge" for k, _ in node.value)
        loader.flatten_mapping(node)  # puts the entries of '<<' merge keys first
        n_merged = len(node.value) - n_explicit
        out: dict = {}
        explicit: set = set()
        for i, (key_node, value_node) in enumerate(node.value):
            key = loader.construct_object(key_node, deep=True)
            if not isinstance(key, (str, int, float, bool)):
                raise _BadKey(key_node, path, "a mapping key must be a plain scalar")
            if i >= n_merged:  # an explicit key overrides a merged one but may not repeat itself
                if key in explicit:
                    raise _BadKey(key_node, path + (key,), "duplicate key")
                explicit.add(key)
            lines[path + (key,)] = key_node.start_mark.line + 1
            out[key] = _build(loader, value_node, path + (key,), lines, counter)
        return out
    if isinstance(node, SequenceNode):
        return [_build(loader, v, path + (i,), lines, counter) for i, v in enumerate(node.value)]
    assert isinstance(node, ScalarNode)
    return loader.construct_object(node, deep=True)


class _TooLarge(Exception):
    pass


class _BadKey(Exception):
    def __init__(self, node, path: Path_, reason: str):
        self.line, self.path, self.reason = node.start_mark.line + 1, path, reason


def parse_value(text: str) -> Any:
    """One YAML value as given on a command line (YAML 1.2 floats such as 2e-4 included), within
    the limits of a file's; raises ValueError saying why it is not one."""
    if len(text) > MAX_VALUE_CHARS:
        raise ValueError(f"longer than {MAX_VALUE_CHARS} characters")
    loader = _Loader(text)
    try:
        node = _checked(loader.get_single_node())
        return None if node is None else _build(loader, node, (), {}, [0])
    except RecursionError:
        raise ValueError(f"nested deeper than {MAX_DEPTH} levels") from None
    except (yaml.YAMLError, _TooLarge, _BadKey) as exc:
        raise ValueError(getattr(exc, "reason", None) or str(exc)) from None
    finally:
        loader.dispose()


def file_problem(path: str | Path, what: str, limit: int | None = None) -> str | None:
    """Why path cannot be read as what (None: it can): missing, unreadable, not a regular file (a
    folder; a FIFO or a device, which could block or never end), or over limit bytes."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        return f"no such file (expected {what})"
    except OSError as exc:
        return f"cannot read it: {exc.strerror}"
    if stat.S_ISDIR(info.st_mode):
        return f"is a folder, not {what}"
    if not stat.S_ISREG(info.st_mode):
        return f"is not a regular file (a FIFO, a device, a socket); expected {what}"
    if limit is not None and info.st_size > limit:
        return f"is {info.st_size} bytes; {what} is at most {limit}"
    return None


def read_regular(path: str | Path, limit: int, what: str) -> bytes:
    """The bytes of an input file (file_problem's checks first); raises InputError naming it otherwise."""
    name = str(path)
    if (why := file_problem(path, what, limit)) is not None:
        raise InputError([Problem(name, None, "", why)])
    try:
        with open(path, "rb") as f:
            data = f.read(limit + 1)
    except OSError as exc:
        raise InputError([Problem(name, None, "", f"cannot read it: {exc.strerror}")]) from None
    if len(data) > limit:  # it grew while being read
        raise InputError([Problem(name, None, "", f"is over {limit} bytes; {what} is at most {limit}")])
    return data


# The documents parsed in this process, by their bytes: a sweep reads its base scenario and robot
# once per point (check and run), so the parse, not the read, is what repeats.
_PARSED: dict[bytes, tuple[Any, dict]] = {}
PARSED_KEPT, PARSED_AT_MOST = 32, 1 << 18  # documents, bytes each


def read_yaml(path: str | Path) -> tuple[Any, dict[Path_, int]]:
    """Parse one YAML document; returns the data and the line of every key path (a copy of its own:
    callers may change it)."""
    path = Path(path)
    raw = read_regular(path, MAX_BYTES, "a YAML file")
    if (seen := _PARSED.get(raw)) is None:
        seen = _parse(raw, str(path))
        if len(raw) <= PARSED_AT_MOST:
            if len(_PARSED) >= PARSED_KEPT:
                _PARSED.pop(next(iter(_PARSED)))
            _PARSED[raw] = seen
    return copy.deepcopy(seen[0]), dict(seen[1])


def _parse(raw: bytes, name: str) -> tuple[Any, dict[Path_, int]]:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError([Problem(name, None, "", "not a UTF-8 text file (binary content?)")]) from None
    if "\x00" in text:
        raise InputError([Problem(name, None, "", "not a text file (contains NUL bytes)")])
    lines: dict[Path_, int] = {}
    loader = None
    try:
        loader = _Loader(text)  # the reader already refuses control characters
        node = _checked(loader.get_single_node())
        if node is None:
            raise InputError([Problem(name, None, "", "the file is empty; expected a YAML mapping")])
        data = _build(loader, node, (), lines, [0])
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark else None
        raise InputError([Problem(name, line, "", f"YAML syntax error: {exc.problem or exc.context}")]) from None
    except yaml.reader.ReaderError as exc:
        raise InputError([Problem(name, None, "", f"not a YAML text: character #x{exc.character:04x} at byte "
                                                  f"{exc.position} is not allowed")]) from None
    except yaml.YAMLError as exc:
        raise InputError([Problem(name, None, "", f"YAML error: {exc}")]) from None
    except _BadKey as exc:
        raise InputError([Problem(name, exc.line, key_path(exc.path), exc.reason)]) from None
    except _TooLarge as exc:
        raise InputError([Problem(name, None, "", f"document too large: {exc}")]) from None
    except RecursionError:
        raise InputError([Problem(name, None, "", f"document too large: nested deeper than {MAX_DEPTH} "
                                                  "levels")]) from None
    finally:
        if loader is not None:
            loader.dispose()
    return data, lines


def merged(base, child):
    """child over base, mapping by mapping (what extends: does); a mapping whose 'type' changes (a union
    member) is replaced, not merged; anything else replaces."""
    if not (isinstance(base, dict) and isinstance(child, dict)) or base.get("type", child.get("type")) != child.get(
            "type", base.get("type")):
        return copy.deepcopy(child)
    out = copy.deepcopy(base)
    for key, value in child.items():
        out[key] = merged(base[key], value) if key in base else copy.deepcopy(value)
    return out


def line_of(lines: dict, loc: Path_):
    """The line of the deepest prefix of loc that the document has (a missing key: its parent).
    An entry is a line number, or (file, line) for keys that came from another file."""
    for n in range(len(loc), -1, -1):
        if tuple(loc[:n]) in lines:
            return lines[tuple(loc[:n])]
    return None


def problem_at(file: str, lines: dict, loc: Path_, reason: str, key: str | None = None) -> Problem:
    entry = line_of(lines, loc)
    if isinstance(entry, tuple):
        file, entry = entry
    return Problem(file, entry, key_path(loc) if key is None else key, reason)


def _user_loc(loc: tuple, data: Any) -> tuple:
    """loc as the document's key path: without the tags pydantic puts in for a union's member (a
    `type: normal` delay adds 'normal'; a validator adds 'function-…'), which are not keys."""
    if data is None:
        return tuple(p for p in loc if not (isinstance(p, str) and p.startswith("function-")))
    out, node = [], data
    for part in loc:
        if isinstance(part, str) and part.startswith("function-"):
            continue
        if isinstance(node, dict) and part not in node and node.get("type") == part:
            continue  # the discriminator's value: the member pydantic chose
        if isinstance(part, str) and not isinstance(node, (dict, list)) and out:
            continue  # below a scalar: the name of a union member it was tried as ('float', 'list[float]')
        out.append(part)
        node = node[part] if isinstance(node, dict) and part in node else (
            node[part] if isinstance(node, list) and isinstance(part, int) and part < len(node) else None)
    return tuple(out)


_QUANTITY = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*[^\d\s.,+-][^,]*$")  # "10 kHz", "2ms"


def models_in(tp) -> list[type[pydantic.BaseModel]]:
    """The models a field's type refers to (through Optional, Union, list, dict, Annotated)."""
    if isinstance(tp, type) and issubclass(tp, pydantic.BaseModel):
        return [tp]
    return [m for arg in typing.get_args(tp) for m in models_in(arg)]


def _keys_at(model, loc: tuple, data: Any) -> list[str]:
    """The keys the model accepts in the mapping at loc (its YAML names), for a "did you mean"."""
    candidates, node = [model], data
    for part in loc:
        node = node[part] if isinstance(node, (dict, list)) and _has(node, part) else None
        if isinstance(part, int):
            continue  # a list item or a dict entry: models_in took the item type already
        candidates = [m for c in candidates for name, f in c.model_fields.items() if (f.alias or name) == part
                      for m in models_in(f.annotation)]
        if isinstance(node, dict) and "type" in node:  # a discriminated union: the member the data names
            candidates = [m for m in candidates if "type" in m.model_fields and
                          node["type"] in typing.get_args(m.model_fields["type"].annotation)] or candidates
    return sorted({f.alias or name for m in candidates for name, f in m.model_fields.items()})


def field_at(model, key: str):
    """The field a dotted key names (``network.latency.mean``), through unions (the first member
    that has it) and lists or mappings of models; None where no model declares it."""
    candidates, found = [model], None
    for part in key.split("."):
        if part.isdigit():
            continue  # a list item or a dict entry: models_in took the item type already
        fields = [f for c in candidates for name, f in c.model_fields.items() if (f.alias or name) == part]
        if not fields:
            return None
        found = fields[0]
        candidates = [m for f in fields for m in models_in(f.annotation)]
    return found


def _has(node, part) -> bool:
    return part in node if isinstance(node, dict) else isinstance(part, int) and 0 <= part < len(node)


def _reason(err: dict, model, loc: tuple, data: Any) -> str:
    """pydantic's message in the user's words: the value given, a unit hint, a "did you mean"."""
    kind = err["type"]
    if kind == "extra_forbidden":
        known = _keys_at(model, loc[:-1], data) if model is not None else []
        close = difflib.get_close_matches(str(loc[-1]), known, n=1, cutoff=0.6)
        return "unknown key" + (f" (did you mean '{close[0]}'?)" if close else "")
    if kind == "missing":
        return "required key is missing"
    if kind == "value_error":
        return str(err["ctx"]["error"])  # our own validators' text, without pydantic's prefix
    msg, given = err["msg"], err.get("input")
    if not isinstance(given, (str, int, float)):
        return msg
    shown = repr(given) if len(repr(given)) <= 40 else repr(given)[:37] + "..."
    if kind == "literal_error" and isinstance(given, str):
        close = difflib.get_close_matches(given, re.findall(r"'([^']+)'", msg), n=1, cutoff=0.5)
        return msg + f" (got {shown}" + (f"; did you mean '{close[0]}'?)" if close else ")")
    msg += f" (got {shown})"
    if isinstance(given, str) and _QUANTITY.match(given):
        msg += "; numbers are plain SI values without a unit (Hz, s, rad, N m: see 'vdcsim schema')"
    return msg


def problems_from_validation(exc: pydantic.ValidationError, file: str, lines: dict[Path_, int],
                             prefix: Path_ = (), data: Any = None, model=None) -> list[Problem]:
    out = []
    for err in exc.errors(include_url=False):
        loc = prefix + _user_loc(err["loc"], data)
        out.append(problem_at(file, lines, loc, _reason(err, model, _user_loc(err["loc"], data), data)))
    merged: dict[tuple, Problem] = {}  # a value tried as each member of a union: one problem, every reason
    for problem in out:
        key = (problem.file, problem.line, problem.key)
        seen = merged.get(key)
        merged[key] = problem if seen is None else Problem(seen.file, seen.line, seen.key,
                                                           f"{seen.reason}; or: {problem.reason}")
    return list(merged.values())


def validate(model: type[M], data: Any, file: str, lines: dict[Path_, int], prefix: Path_ = ()) -> M:
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as exc:
        raise InputError(problems_from_validation(exc, file, lines, prefix, data, model)) from None


def load(model: type[M], path: str | Path) -> M:
    """Read and validate a YAML file against a pydantic model, reporting every problem at once."""
    data, lines = read_yaml(path)
    return validate(model, data, str(path), lines)
