"""granstress.report.sections.triangular: Tr(P.S) = 0, the chirality of P, FPA."""

from __future__ import annotations

import numpy as np

from granstress.report.sections import triangular


def test_the_section_passes_alone(section_alone):
    sec = section_alone("triangular")
    assert [f.name for f in sec.figures] == ["triangular-fpa"]
    assert sec.results["ensemble"] == 20


def test_permutation_signs():
    assert triangular.perm_sign((0, 1, 2)) == 1
    assert triangular.perm_sign((1, 0, 2)) == -1
    assert triangular.perm_sign((1, 2, 0)) == 1
    assert triangular.perm_sign((2, 1, 0)) == -1


def test_the_closed_form_against_the_engine_on_one_array():
    arr = triangular.triangular_array(5)
    from granstress.periodic.analysis import analyze

    an = analyze(arr)
    c = triangular.compare(5, arr, an)
    assert c.subspace_distance < 1e-9 and c.eq6_residual < 1e-10
    assert abs(c.isotropic_residual - c.isotropic_closed) < 1e-10
    r = triangular.relabel(arr, an)
    assert r.sign_deviation < 1e-10 and r.engine_distance < 1e-9 and r.mirror_sum < 1e-10
    assert r.odd_change > 1.0


def test_tuning_the_twist_reaches_tr_p_zero_and_fpa():
    for seed in range(20):
        t = triangular.tune_twist(seed)
        if isinstance(t, float):
            break
    else:
        raise AssertionError("no geometry with a root of Tr P")
    assert abs(t) <= triangular.TWIST_RANGE
    a = triangular.tuned_array(seed)
    assert a.twist == t and abs(a.trace_over_norm) < 1e-10
    assert (a.class_tuned, a.class_detuned, a.mismatches) == ("FPA", "GL", 0)
    assert triangular.isotropic_closed_form(np.diag([1.0, -1.0])) == 0.0
