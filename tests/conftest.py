"""Shared fixtures; every hypothesis test is derandomised.

The report's sections are computed once per test session (:func:`quick_section`, on
demand, quick settings) and ``granstress reproduce --quick`` runs once per session
(:func:`quick_report`) on those same sections: the section tests, the report tests, the
browser test and the documentation test of ``results.json`` share them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# Every hypothesis test is derandomised (reproducible), whatever its own settings say.
settings.register_profile("granstress", derandomize=True, deadline=None)
settings.load_profile("granstress")


#: Fixtures whose tests need the report's sections or the whole quick report: such a
#: test is in the slow tier (the report computes every section, about half a minute).
_REPORT_FIXTURES = frozenset({"quick_report", "quick_section", "section_alone"})

#: Slow tests (the longest of the fast tier, measured with ``--durations``) in files being
#: restructured now, marked here by node id until their files carry the marker themselves.
_SLOW_ELSEWHERE = (
    "tests/cli/test_cli_analyze.py::test_bloch_scan_square_lattice",
    "tests/cli/test_cli_analyze.py::test_subprocess_good_and_bad",
    "tests/cli/test_cli_ensemble.py::test_resume_after_sigkill_stores_what_a_clean_run",
    "tests/cli/test_cli_ensemble.py::test_status_rows_export_and_summary",
    "tests/cli/test_cli_ensemble.py::test_errors_are_one_line_with_exit_2",
    "tests/cli/test_cli_ensemble_hardening.py::test_a_store_killed_while_being_created",
    "tests/cli/test_cli_ensemble_hardening.py::test_damaged_row_files_count_as_not_done",
    "tests/cli/test_cli_ensemble_hardening.py::test_no_output_inside_a_store_and_no_empty",
    "tests/cli/test_cli_ensemble_hardening.py::test_status_of_a_damaged_spec_is_one_line",
    "tests/cli/test_cli_ensemble_hardening.py::test_summary_plot_refuses_unknown_formats",
    "tests/cli/test_cli_ensemble_hardening.py::test_workers_are_capped_to_the_machine",
    "tests/cli/test_cli_import.py::test_jammed_backbone_analysis_counts",
    "tests/cli/test_cli_jam.py::test_console_script_plain_progress",
    "tests/cli/test_cli_modes.py::test_stable_and_unstable_cuts",
    "tests/cli/test_hardening_outputs.py::test_a_lone_surrogate_in_the_description_prints",
    "tests/cli/test_hardening_outputs.py::test_closed_stdout_is_one_line_exit_1_and_leaves",
    "tests/cli/test_hardening_outputs.py::test_full_stdout_is_one_line_exit_1_and_leaves",
    "tests/cli/test_hardening_reproduce.py::test_a_signal_during_the_report_removes",
    "tests/cli/test_hardening_reproduce.py::test_a_signal_keeps_a_previous_report",
    "tests/cli/test_hardening_reproduce.py::test_sigint_during_start_up_is_one_line",
    "tests/cli/test_hardening_reproduce.py::test_sigint_during_the_heavy_imports",
    "tests/cli/test_hardening_streams.py::test_a_fifo_or_a_folder_is_refused",
    "tests/cli/test_hardening_streams.py::test_a_read_only_output_is_refused_and_kept",
    "tests/cli/test_hardening_streams.py::test_a_signal_during_shutdown_exits_with_its_code",
    "tests/cli/test_hardening_streams.py::test_a_signal_just_after_the_output_is_one_line",
    "tests/cli/test_hardening_streams.py::test_dev_null_and_dev_stdout_are_written_straight",
    "tests/cli/test_hardening_streams.py::test_import_refuses_to_write_over_its_input",
    "tests/ensembles/test_ensemble_runner.py::test_one_and_two_workers_store_the_same_rows",
    "tests/ensembles/test_ensemble_runner.py::test_a_separately_started_scheduler",
    "tests/model/test_inputs.py::test_the_bloch_scan_takes_the_same_inputs",
    "tests/model/packings/test_jamming.py::test_excess_contacts_grow_with_pressure",
    "tests/model/packings/test_lammps_engine.py::test_lammps_and_numpy_agree_statistically",
    "tests/periodic/test_bloch.py::test_isostatic_packing_is_floppy_as_a_tiling_at_first",
    "tests/periodic/test_bloch.py::test_sparse_path_agrees_with_dense_svd",
    "tests/periodic/test_large_cells.py::test_delaunay_sphere_network_counts[3-40]",
    "tests/transmission/test_elastic_response.py::test_ordered_spring_lattice_follows_the",
)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests that need the report, and those listed in ``_SLOW_ELSEWHERE``,
    ``slow`` (the fast tier, ``pytest -m "not slow"``, leaves them out)."""
    slow = pytest.mark.slow
    for item in items:
        if _REPORT_FIXTURES & set(getattr(item, "fixturenames", ())) or item.nodeid.startswith(
            _SLOW_ELSEWHERE
        ):
            item.add_marker(slow)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def quick_section() -> Callable[[str], object]:
    """``quick_section(key)``: the report's section ``key`` computed with the quick
    settings (:func:`granstress.report.runner.run_section`), once per session."""
    from granstress.report.core import Settings
    from granstress.report.runner import run_section
    from granstress.report.sections import SECTIONS

    done: dict[str, object] = {}

    def get(key: str):
        if key not in done:
            spec = next(s for s in SECTIONS if s.key == key)
            done[key] = run_section(spec, Settings(quick=True))
        return done[key]

    return get


#: What a section's computation fills (everything but its name, timing and verdict).
_FILLED = ("text", "notes", "tables", "figures", "checks", "results", "available", "missing")


@pytest.fixture(scope="session")
def quick_report(
    tmp_path_factory: pytest.TempPathFactory, quick_section: Callable[[str], object]
) -> tuple[Path, int]:
    """``granstress reproduce --quick --out DIR`` once per session: (DIR, exit code).

    The command runs in full (parsing, the runner, rendering, the atomic move into
    place); each section's computation hands over the section that
    :func:`quick_section` computed with the same settings (quick, seed 2024), so no
    section is computed twice in a session.
    """
    import granstress.report.sections as registry
    from granstress.cli import main
    from granstress.report.core import SectionSpec

    def replay(key: str):
        def compute(sec, st) -> None:
            assert st.quick and st.seed == 2024 and not st.full, st
            done = quick_section(key)
            for name in _FILLED:
                setattr(sec, name, getattr(done, name))
            if done.error:
                raise RuntimeError(done.error)

        return compute

    specs = tuple(SectionSpec(s.key, s.title, s.paper, replay(s.key)) for s in registry.SECTIONS)
    out = tmp_path_factory.getbasetemp() / "granstress-quick-report"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(registry, "SECTIONS", specs)
        rc = main(["reproduce", "--quick", "--out", str(out), "--no-progress"])
    return out, rc
