import os
import shutil

import pytest

# .ci/run sets SKYCELL_REQUIRE_ALL=1: there a missing binary or Ray fails
# the test instead of skipping it.
REQUIRE_ALL = os.environ.get("SKYCELL_REQUIRE_ALL") == "1"


def need(what: str):
    if REQUIRE_ALL:
        pytest.fail(f"{what} is required (SKYCELL_REQUIRE_ALL=1)")
    pytest.skip(f"{what} not available")


@pytest.fixture(scope="session")
def skycell_bin() -> str:
    path = os.environ.get("SKYCELL_BIN") or shutil.which("skycell")
    if not path or not os.path.exists(path):
        need("the skycell binary ($SKYCELL_BIN)")
    return os.path.abspath(path)
