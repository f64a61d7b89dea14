"""The hand mutants of tools/mutation.py still apply: each names text that occurs once in its file
(a refactoring that moves the code must move the mutant too, or the habit silently stops)."""
import importlib.util

from tests.support.checks import ROOT


def test_every_hand_mutant_names_text_found_once_in_its_file():
    spec = importlib.util.spec_from_file_location("mutation", ROOT / "tools" / "mutation.py")
    mutation = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mutation)
    assert len(mutation.HAND) >= 40
    for name, edits in mutation.HAND:
        for file, text, replacement in edits:
            source = (ROOT / file).read_text()
            assert source.count(text) == 1, f"{name}: {file} holds {source.count(text)} of {text!r}"
            assert replacement != text
    for package, tests in mutation.TESTS.items():
        for t in tests:
            assert (ROOT / "tests" / f"{t}.py").is_file(), (package, t)
