"""Test-suite policy: a skip is a failure unless the test is marked ``optional``.

A missing data file or package must never turn a check into a pass. Tests that may legitimately
not run somewhere (a GPU-only test on a CPU machine) carry ``@pytest.mark.optional`` and keep
their skips; xfail outcomes are left alone. Loaded by tests/conftest.py.
"""

import pytest

ADVICE = "mark the test @pytest.mark.optional if it may legitimately not run"


def _reason(longrepr) -> str:
    """The reason of a skip report (its longrepr is (file, line, reason) or text)."""
    return str(longrepr[2] if isinstance(longrepr, tuple) and len(longrepr) == 3 else longrepr)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    """Turns the skip of a test not marked ``optional`` into a failure (xfails stay as they are)."""
    report = yield
    if (
        report.skipped
        and not hasattr(report, "wasxfail")
        and item.get_closest_marker("optional") is None
    ):
        report.outcome = "failed"
        report.longrepr = (
            f"skipped, which counts as a failure here: {_reason(report.longrepr)} ({ADVICE})"
        )
    return report


@pytest.hookimpl(wrapper=True)
def pytest_make_collect_report(collector):
    """Turns a skip at collection (a whole module skipped) into a failure."""
    report = yield
    if report.skipped:
        report.outcome = "failed"
        report.longrepr = (
            f"{collector.nodeid} skipped at collection, which counts as a failure here: "
            f"{_reason(report.longrepr)} ({ADVICE})"
        )
    return report
