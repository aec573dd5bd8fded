"""The jamming protocol run in LAMMPS (granstress.model.packings.lammps_engine).

LAMMPS is a test dependency (the ``lammps`` and ``mpich`` wheels are in the
``test`` extra), so these tests run the real engine on small systems.
"""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from granstress.model.packings import jamming as J
from granstress.model.packings import lammps_engine as E


def _law_forces(r: J.JamResult) -> np.ndarray:
    """The force law applied to the geometry of a result, per backbone contact."""
    x = r.positions
    branch = x[r.pairs[:, 1]] + r.images * r.box - x[r.pairs[:, 0]]
    s = r.radii[r.pairs[:, 0]] + r.radii[r.pairs[:, 1]]
    ov = 1 - np.linalg.norm(branch, axis=1) / s
    assert np.all(ov > 0)
    return ov ** (J.LAWS[r.law] - 1) / s


@pytest.mark.parametrize(("d", "law"), [(2, "harmonic"), (3, "hertz")])
def test_lammps_reaches_the_pressure_with_the_same_force_law(d, law):
    r = E.jam_lammps(d, 64, 1e-3, law=law, seed=1)
    assert r.engine == "lammps"
    assert abs(r.pressure / 1e-3 - 1) <= J.PRESSURE_RTOL
    # LAMMPS's contact forces (compute pair/local) are the numpy engine's law
    assert np.allclose(r.forces, _law_forces(r), rtol=1e-9)
    # force balance close to round-off (FIRE of LAMMPS, no Newton polish)
    assert r.residual < 1e-9
    array = r.to_array()
    assert array.n_grains == r.grains and array.n_contacts == r.contacts
    assert r.excess_contacts >= 0


@pytest.mark.parametrize(("d", "law"), [(2, "harmonic"), (3, "hertz")])
def test_lammps_and_numpy_agree_from_the_same_state(d, law):
    # from the same jammed state, both engines decompress to the same minimum
    q = J.jam(d, 64, 1e-3, law=law, seed=2)
    a = J.jam(d, 64, 5e-4, law=law, seed=2, start=(q.positions, q.box))
    b = E.jam_lammps(d, 64, 5e-4, law=law, seed=2, start=(q.positions, q.box))
    assert b.packing_fraction == pytest.approx(a.packing_fraction, rel=1e-4)
    assert b.pressure == pytest.approx(a.pressure, rel=2 * J.PRESSURE_RTOL)
    # a grain whose contacts carry round-off forces may be a rattler in one and not
    # in the other: at most one grain and its d + 1 contacts differ
    assert abs(b.grains - a.grains) <= 1
    assert abs(b.contacts - a.contacts) <= d + 1


def test_lammps_and_numpy_agree_statistically():
    # different minimisers from the same random start find different minima; the
    # ensembles must agree: mean packing fraction within 4 standard errors
    seeds = range(6)
    a = np.array([J.jam(2, 64, 1e-3, seed=s).packing_fraction for s in seeds])
    b = np.array([E.jam_lammps(2, 64, 1e-3, seed=s).packing_fraction for s in seeds])
    se = np.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))
    assert abs(a.mean() - b.mean()) <= 4 * se + 1e-4
    assert 0.82 < b.mean() < 0.86


def test_frictional_lammps_packing_is_a_valid_array():
    r = E.jam_lammps(2, 64, 1e-3, law="harmonic", seed=1, friction=0.5)
    assert r.friction == 0.5
    assert abs(r.pressure / 1e-3 - 1) <= 1e-2
    assert r.forces.shape == (r.contacts, 2)  # normal and tangential parts
    array = r.to_array()
    assert bool(array.friction.all())
    assert array.n_grains == r.grains
    f = array.force_vectors
    n = array.normals
    fn = np.einsum("ij,ij->i", f, n)
    ft = np.linalg.norm(f - fn[:, None] * n, axis=1)
    assert np.all(fn > 0)
    # Coulomb: |f_t| <= mu f_n, and some contacts carry tangential force
    assert np.all(ft <= 0.5 * fn * (1 + 1e-6) + 1e-12)
    assert np.max(ft / fn) > 0.05
    # force balance of every backbone grain (damped dynamics: to FRICTION_FTOL)
    F = np.zeros((array.n_grains, 2))
    np.add.at(F, array.between[:, 1], f)
    np.add.at(F, array.between[:, 0], -f)
    assert np.max(np.abs(F)) / np.mean(np.linalg.norm(f, axis=1)) <= E.FRICTION_FTOL
    # frictional grains jam looser, with fewer contacts, than frictionless ones
    q = J.jam(2, 64, 1e-3, seed=1)
    assert r.packing_fraction < q.packing_fraction
    assert r.mean_coordination < q.mean_coordination


def test_missing_lammps_is_a_one_line_error(monkeypatch):
    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name == "lammps":
            raise ImportError("No module named 'lammps'")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(E.LammpsMissing) as exc:
        E.load_lammps()
    assert "install granstress[lammps]" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_lammps_errors_are_one_line(monkeypatch):
    # LAMMPS raises a plain Exception with its own text: it becomes one line, exit code 1
    err = E.lammps_error(Exception("ERROR on proc 0: Failed to allocate 8000000000 bytes\n"))
    assert isinstance(err, E.LammpsError) and err.exit_code == 1
    assert "out of memory" in str(err) and "\n" not in str(err)

    def fail(self, *args, **kwargs):
        raise Exception("ERROR on proc 0: Failed to allocate 1 bytes for array atom:x")

    monkeypatch.setattr(E.LammpsSystem, "_setup", fail)
    with pytest.raises(E.LammpsError, match="LAMMPS ran out of memory"):
        E.jam_lammps(2, 64, 1e-3, seed=1)
