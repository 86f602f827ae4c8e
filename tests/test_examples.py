"""Every scenario in ``examples/`` passes its schema (a renamed key fails here, not on
a user's machine after an hour of meshing)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mesolab.config import read_toml

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").rglob("*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 10


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_scenario_is_valid(path):
    data = read_toml(path)
    if path.parent.name in ("dem", "fem", "coupling"):
        from importlib import import_module

        import_module(f"mesolab.{path.parent.name}.scenario").load(data)
    elif "silo" in data:
        from mesolab.silo.scenario import load

        load(data)
    else:
        from mesolab.lattice.scenario import parse_scenario

        scenario = parse_scenario(data)
        assert scenario.specimen.dimension in (2, 3)


def _readme_commands() -> list[list[str]]:
    """The ``mesolab ...`` lines of the README's shell blocks, continuations joined and
    comments dropped, as argument lists."""
    import re
    import shlex

    text = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            while "&&" in words:            # the set-up line ends in its command
                words = words[words.index("&&") + 1:]
            if words[:1] == ["mesolab"]:
                commands.append(words[1:])
    return commands


def test_the_readme_commands_parse_and_name_files_that_exist(monkeypatch):
    """Each ``mesolab`` command the README shows is accepted by the parser (a renamed
    option fails here) and every scenario file it names exists."""
    from mesolab.cli import build_parser

    monkeypatch.chdir(Path(__file__).resolve().parents[1])
    commands = _readme_commands()
    assert len(commands) >= 15 and ["demo"] in commands
    for argv in commands:
        if "--help" in argv:
            continue
        build_parser(argv).parse_args(argv)          # SystemExit on a bad option
        for word in argv:
            if word.endswith(".toml"):
                assert Path(word).is_file(), f"README: mesolab {' '.join(argv)}: no {word}"
