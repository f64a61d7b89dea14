"""Which FMU files a run uses: the scenario's, or vdcsim's own, built on demand for n modules."""
from __future__ import annotations

from pathlib import Path

from fmus import variables
from fmus.build import COMMON, DEFAULT_OUT, HERE, build_fmu, token
from fmus.variables import GENERATED

from orchestrator.fmi.portmap import file_version, read_description


SOURCE_FOLDERS = (COMMON, GENERATED, HERE / "master", HERE / "module")  # what a token hashes lies in these


def _current(path: Path, guid: str) -> bool:
    try:
        return read_description(path).guid == guid
    except Exception:
        return False


_checked: dict[tuple, tuple] = {}  # an FMU found current → the versions of its files and sources then


def _versions(files) -> tuple:
    """Each file's path and version (portmap.file_version; None where it does not exist)."""
    out = []
    for f in files:
        try:
            out.append((str(f), file_version(f)))
        except OSError:
            out.append((str(f), None))
    return tuple(out)


def default_fmu(kind: str, n: int, fmi: int, cache: Path | None = None, precision: str = "double") -> Path:
    """vdcsim's master or module FMU (the module's in its precision), rebuilt when the sources or
    tables changed (the token differs). Once found current, it is checked again (its token computed
    from every source) only where a file of it or of the sources has changed since: a sweep's runs
    each saved ~10 ms, twice."""
    own = f"n{n}" if kind == "master" else "module" if precision == "double" else f"module-{precision}"
    folder = (cache or DEFAULT_OUT) / own / f"fmi{fmi}"
    path = folder / f"{variables.MASTER if kind == 'master' else variables.MODULE}.fmu"
    key = (kind, n, fmi, str(folder), precision)
    sources = sorted(f for d in SOURCE_FOLDERS for f in d.iterdir() if f.is_file())
    stamp = _versions([path, *sources])
    if _checked.get(key) == stamp:
        return path
    table = variables.master(n) if kind == "master" else variables.module()
    if not _current(path, token(table, precision=precision)):
        build_fmu(table, fmi, folder, precision=precision)
        stamp = _versions([path, *sources])
    _checked[key] = stamp
    return path


def fmu_paths(sc, n: int, cache: Path | None = None) -> dict[str, Path]:
    f = sc.fmus
    master = f.master_path
    return {"master": Path(master) if master else default_fmu("master", n, f.fmi_version, cache),
            "module": Path(f.module) if f.module else default_fmu("module", n, f.fmi_version, cache, f.precision)}
