"""``granstress elastic FILE [--json] [--no-prestress] [--dos]``: elasticity of a packing.

The computation is the library's :func:`granstress.periodic.elastic.elastic`; this
module parses the options and renders the result.
"""

from __future__ import annotations

import argparse

from granstress.cli.common import emit

__all__ = ["register", "run"]


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``elastic`` sub-command.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The object returned by ``ArgumentParser.add_subparsers``.

    Returns
    -------
    argparse.ArgumentParser
        The new sub-parser.
    """
    p = subparsers.add_parser(
        "elastic",
        help="elastic tensor, bulk and shear moduli of a packing of compliant grains",
        description="The stiffness matrix of a periodic packing of frictionless spheres or "
        "disks in its fixed cell (contact stiffness plus prestress), its zero modes, and "
        "the elastic tensor under an affine strain of cell and grains followed by the "
        "non-affine relaxation; stiffnesses from the array's interaction law, its "
        "contact stiffnesses, or unit springs (docs/elastic.md).",
    )
    p.add_argument(
        "file", metavar="FILE", help="array file (JSON or TOML) or a packing file to import"
    )
    p.add_argument("--json", action="store_true", help="print the machine-readable report")
    p.add_argument(
        "--no-prestress",
        action="store_true",
        help="drop the prestress term -(f/r)(I - nn) of every contact (keep k n n only)",
    )
    p.add_argument(
        "--dos",
        action="store_true",
        help="also the vibrational density of states and omega* (every mode up to 10^4 "
        "unknowns, else the lowest 200)",
    )
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``granstress elastic``."""
    from granstress.core.serialize import dumps
    from granstress.periodic.elastic import density_of_states, elastic, elastic_system

    system = elastic_system(args.file, prestress=not args.no_prestress)
    result = elastic(system.array, system=system)
    dos = density_of_states(system.array, system=system) if args.dos else None
    if args.json:
        doc = result.to_dict()
        if dos is not None:
            doc["density_of_states"] = dos.to_dict()
        emit(dumps(doc))
    else:
        text = _summary(result)
        if dos is not None:
            star = "n/a (lowest modes only)" if dos.omega_star is None else f"{dos.omega_star:.4g}"
            text += (
                f"density of states: {len(dos.frequencies)} modes ({dos.method}), "
                f"lowest frequency {dos.frequencies[0]:.4g}, omega* = {star}\n"
            )
        emit(text)
    return 0


def _summary(r) -> str:
    lines = [
        f"{r.dimension}D packing: {r.grains} grains, {r.contacts} contacts "
        f"(excess {r.excess_contacts} over isostatic)",
        f"stiffness: {r.stiffness_source}; prestress {'on' if r.prestress else 'off'} "
        f"(forces: {r.prestress_forces}); pressure {r.pressure:.6g}",
    ]
    dec = r.zero_mode_decision
    gap = (
        f"smallest kept {dec.smallest_kept:.3g}"
        if dec.smallest_kept is not None
        else "nothing kept"
    )
    if dec.largest_dropped is not None:
        gap += f", largest dropped {dec.largest_dropped:.3g}"
    lines.append(
        f"zero modes beyond translations: {r.zero_modes}, unstable modes: {r.unstable_modes} "
        f"(relative eigenvalues of the pinned stiffness matrix: {gap}; tolerance {dec.rtol:g})"
    )
    if not r.rigid:
        lines.append("not rigid: no elastic tensor (the solve would be singular)")
        lines.append(
            f"affine moduli only: B_aff = {r.affine_bulk_modulus:.6g}, "
            f"G_aff = {r.affine_shear_modulus:.6g}"
        )
        return "\n".join(lines) + "\n"
    ratio = r.shear_modulus / r.bulk_modulus if r.bulk_modulus else float("nan")
    lines += [
        f"bulk modulus B = {r.bulk_modulus:.6g}   (affine {r.affine_bulk_modulus:.6g})",
        f"shear modulus G = {r.shear_modulus:.6g}   (affine {r.affine_shear_modulus:.6g})",
        f"G/B = {ratio:.6g}",
    ]
    if dec.warning():
        lines.append(f"warning: {dec.warning()}")
    return "\n".join(lines) + "\n"
