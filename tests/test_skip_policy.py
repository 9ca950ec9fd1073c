"""The suite's skip policy (tests/skip_policy.py): a skip fails unless the test is optional."""

from pathlib import Path

import skip_policy


def test_unmarked_skips_fail_and_optional_ones_stay_skipped(pytester):
    pytester.makeconftest(Path(skip_policy.__file__).read_text())
    pytester.makeini("[pytest]\nmarkers =\n    optional: may not run here\n")
    pytester.makepyfile(
        test_inner="""
        import pytest

        @pytest.fixture
        def data_file():
            pytest.skip("data file absent")

        def test_skips_in_its_body():
            pytest.skip("no data")

        def test_skips_in_a_fixture(data_file):
            pass

        @pytest.mark.skipif(True, reason="never here")
        def test_skipif():
            pass

        @pytest.mark.optional
        def test_optional_skip():
            pytest.skip("no GPU")

        @pytest.mark.xfail(reason="known")
        def test_expected_failure():
            assert False

        def test_passes():
            assert True
        """,
        test_module_skip="""
        import pytest
        pytest.importorskip("a_package_that_is_not_installed")

        def test_never_collected():
            pass
        """,
    )
    result = pytester.runpytest("-p", "no:cacheprovider", "--continue-on-collection-errors")
    outcomes = result.parseoutcomes()
    # the body skip fails in its call; the fixture skip, the skipif and the module skip fail in
    # setup or collection (errors)
    assert outcomes.get("failed") == 1 and outcomes.get("errors") == 3, outcomes
    assert (
        outcomes.get("skipped") == 1
        and outcomes.get("xfailed") == 1
        and outcomes.get("passed") == 1
    ), outcomes
    assert result.ret != 0
    result.stdout.fnmatch_lines(["*skipped, which counts as a failure here: Skipped: no data*"])
    result.stdout.fnmatch_lines(
        ["*test_module_skip.py skipped at collection, which counts as a failure*"]
    )
    for line in (
        "FAILED test_inner.py::test_skips_in_its_body*",
        "ERROR test_module_skip.py*",
        "ERROR test_inner.py::test_skips_in_a_fixture*",
        "ERROR test_inner.py::test_skipif*",
    ):
        result.stdout.fnmatch_lines([line])
