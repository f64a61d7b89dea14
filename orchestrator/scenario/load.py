"""A scenario read from its file: `extends:` chains, `--set` overrides, paths relative to the file,
the robot it names, validated whole.
"""
from __future__ import annotations

import copy
from pathlib import Path

from controllers.description.robot import Robot, load_robot
from controllers.description.yamlio import (InputError, Problem, key_path, merged, parse_value, problem_at,
                                              read_yaml, validate)
from orchestrator.scenario.checks import check_against_robot
from orchestrator.scenario.model import Scenario

MAX_EXTENDS = 16  # scenarios in an `extends:` chain

def apply_overrides(data: dict, overrides: list[str], lines: dict, sources: list[str] | None = None) -> dict:
    """--set key.path=value: the value is read as YAML; the key path must name an existing mapping.
    Each overridden key goes into lines as its own source (sources: what to call each override;
    default '--set key=value'), so that a problem with it is reported there, not at a line of the file."""
    data = copy.deepcopy(data)
    problems = []
    for i, item in enumerate(overrides):
        key, sep, raw = item.partition("=")
        source = sources[i] if sources else f"--set {item if len(item) <= 80 else item[:77] + '...'}"
        if not sep or not key or "" in key.split("."):
            problems.append(Problem(source, None, "", "expected key.path=value"))
            continue
        try:
            value = parse_value(raw)
        except ValueError as exc:
            problems.append(Problem(source, None, key, f"the value is not YAML: {exc}"))
            continue
        parts, node, loc = key.split("."), data, ()
        for depth, part in enumerate(parts):
            if not isinstance(node, dict):
                problems.append(Problem(source, None, key, f"'{key_path(loc)}' is not a mapping"))
                break
            part = _key(node, part)
            loc += (part,)
            if depth < len(parts) - 1:
                lines.setdefault(loc, (source, None))  # a mapping the file lacks: this --set made it
                node = node.setdefault(part, {})
                continue
            node[part] = value
            for known in [k for k in lines if k[:len(loc)] == loc]:
                del lines[known]  # what the file said there is gone: its problems are this --set's
            lines[loc] = (source, None)
    if problems:
        raise InputError(problems)
    return data


def _key(node: dict, part: str):
    """A key path's part as the mapping holds it: a number where YAML reads the key as one
    (fmus.modules.3), unless the mapping has it as text."""
    return int(part) if part.isdigit() and part not in node else part


def resolve_robot(sc: Scenario, scenario_path: Path, lines) -> Robot:
    if isinstance(sc.robot, Robot):
        return sc.robot
    path = Path(sc.robot)
    if not path.is_absolute():
        path = scenario_path.parent / path
    if not path.is_file():
        what = "is a folder, not a robot YAML" if path.is_dir() else "not found"
        raise InputError([problem_at(str(scenario_path), lines, ("robot",),
                                     f"robot file '{sc.robot}' {what} (looked for {path})")])
    return load_robot(path)

def _absolute_paths(data: dict, folder: Path) -> dict:
    """Paths in a scenario are relative to its own file: fix them before another file extends it."""
    data = copy.deepcopy(data)
    if isinstance(data.get("robot"), str):
        data["robot"] = str((folder / data["robot"]).resolve())
    fm = data.get("fmus")
    if isinstance(fm, dict):
        for key in ("master", "module"):
            if isinstance(fm.get(key), str):
                fm[key] = str((folder / fm[key]).resolve())
        for spec in [fm.get("master"), *(fm.get("modules") or {}).values()]:
            if isinstance(spec, dict) and isinstance(spec.get("path"), str):
                spec["path"] = str((folder / spec["path"]).resolve())
    return data


def read_scenario(path: Path, chain: tuple = ()) -> tuple[dict, dict]:
    """A scenario's data and key lines; ``extends: other.yaml`` starts from another scenario."""
    if len(chain) >= MAX_EXTENDS:
        raise InputError([Problem(str(chain[-1]), None, "extends", f"more than {MAX_EXTENDS} scenarios extend "
                                                                  "one another")])
    data, lines = read_yaml(path)
    if not isinstance(data, dict):
        raise InputError([Problem(str(path), 1, "", "expected a mapping of scenario keys")])
    if "extends" not in data:
        return data, lines
    base_name = data.pop("extends")
    if not isinstance(base_name, str):
        raise InputError([problem_at(str(path), lines, ("extends",), "expected the path of a scenario file")])
    base = (path.parent / base_name).resolve()
    if base in chain or base == path.resolve():
        raise InputError([problem_at(str(path), lines, ("extends",), f"'{base_name}' extends itself")])
    if not base.exists():
        raise InputError([problem_at(str(path), lines, ("extends",), f"scenario '{base_name}' not found ({base})")])
    base_data, base_lines = read_scenario(base, chain + (path.resolve(),))
    merged_lines = {k: v if isinstance(v, tuple) else (str(base), v) for k, v in base_lines.items()}
    merged_lines.update(lines)
    return merged(_absolute_paths(base_data, base.parent), data), merged_lines


def load_scenario(path: str | Path, overrides: list[str] = (), sources: list[str] | None = None
                  ) -> tuple[Scenario, Robot]:
    """The scenario of a file, with overrides (key.path=value; sources: where each comes from, for
    the messages) applied, validated whole against its robot."""
    path = Path(path)
    data, lines = read_scenario(path)
    if overrides:
        data = apply_overrides(data, list(overrides), lines, sources)
    sc = validate(Scenario, data, str(path), lines)
    # relative FMU paths are relative to the scenario file
    def here(v):
        return str((path.parent / v).resolve()) if v and not Path(v).is_absolute() else v

    foreign = sc.fmus.master_spec
    fmus = {"master": foreign.model_copy(update={"path": here(foreign.path)}) if foreign
            else here(sc.fmus.master), "module": here(sc.fmus.module)}
    fmus["modules"] = {k: spec.model_copy(update={"path": here(spec.path)}) for k, spec in sc.fmus.modules.items()}
    plant = sc.plant.fmu and {"fmu": sc.plant.fmu.model_copy(update={"path": here(sc.plant.fmu.path)})}
    sc = sc.model_copy(update={"fmus": sc.fmus.model_copy(update=fmus),
                               "plant": sc.plant.model_copy(update=plant or {})})
    robot = resolve_robot(sc, path, lines)
    check_against_robot(sc, robot, str(path), lines)
    return sc, robot

