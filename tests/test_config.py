"""The scenario loaders' shared checks of a file's top-level tables."""

import pytest

from mesolab.config import check_tables
from mesolab.errors import InputError


@pytest.mark.parametrize("data, message", [
    ([1, 2], "scenario must be a table (got [1, 2])"),
    ({"mesh": {}, "meshh": {}},
     "meshh is not a known table (expected one of mesh, material, run)"),
    ({"run": {}}, "[mesh] table is required but missing"),
])
def test_bad_tables_raise_one_line_naming_the_table(data, message):
    with pytest.raises(InputError) as error:
        check_tables(data, ("mesh", "material", "run"), required=("mesh", "material"))
    assert str(error.value) == message


def test_known_and_present_tables_pass():
    check_tables({"mesh": {}, "material": {}}, ("mesh", "material", "run"),
                 required=("mesh", "material"))
    check_tables({}, ("mesh",))


def test_a_file_for_another_command_is_named_as_such():
    with pytest.raises(InputError) as error:
        check_tables({"automaton": {}, "silo": {}}, ("specimen", "loading"))
    assert str(error.value) == ("automaton is not a known table (expected one of specimen, "
                                "loading); [automaton] is a table of `mesolab silo` "
                                "scenarios")
