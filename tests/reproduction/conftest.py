"""One short study, shared by the reproduction tests (read-only: tests do not write into it)."""

import pytest

from tceas_ctrl.reproduction import reproduce


@pytest.fixture(scope="session")
def short_run(tmp_path_factory):
    """``(out, summary)`` of a 0.3 s study on one worker (figures drawn after the runs)."""
    out = tmp_path_factory.mktemp("short")
    return out, reproduce(out, T=0.3, jobs=1, progress=False)
