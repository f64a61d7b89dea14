"""Which FMU files a run uses: the scenario's, or vdcsim's own, built on demand for n modules."""
from __future__ import annotations

from pathlib import Path

from fmus import variables
from fmus.build import DEFAULT_OUT, build_fmu, token

from .portmap import read_description


def _current(path: Path, guid: str) -> bool:
    try:
        return read_description(path).guid == guid
    except Exception:
        return False


def default_fmu(kind: str, n: int, fmi: int, cache: Path | None = None, precision: str = "double") -> Path:
    """vdcsim's master or module FMU (the module's in its precision), rebuilt when the sources or
    tables changed (the token differs)."""
    table = variables.master(n) if kind == "master" else variables.module()
    own = f"n{n}" if kind == "master" else "module" if precision == "double" else f"module-{precision}"
    folder = (cache or DEFAULT_OUT) / own / f"fmi{fmi}"
    path = folder / f"{table.model_identifier}.fmu"
    if not _current(path, token(table, precision=precision)):
        build_fmu(table, fmi, folder, precision=precision)
    return path


def fmu_paths(sc, n: int, cache: Path | None = None) -> dict[str, Path]:
    f = sc.fmus
    master = f.master_path
    return {"master": Path(master) if master else default_fmu("master", n, f.fmi_version, cache),
            "module": Path(f.module) if f.module else default_fmu("module", n, f.fmi_version, cache, f.precision)}
