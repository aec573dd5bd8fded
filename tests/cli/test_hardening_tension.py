"""Tensile contacts: every response reports how many contacts pull and how hard, and
warns that a cohesionless packing would open; the existing JSON keys are unchanged."""

from __future__ import annotations

import json

from slabcases import triangle_array

from granstress.cli import main
from granstress.model.io import dumps_array

#: The keys ``respond --json`` wrote before the tension report (all still there).
OLD_KEYS = {
    "dimension", "width", "depth", "layer", "stack", "layer_vectors", "up", "layer_spacing",
    "sides", "floor", "cells", "grains", "unknowns", "equations", "square", "max_span",
    "method", "residual", "residual_relative", "load", "total_load", "reaction",
    "reaction_error", "max_force", "rays", "ray_details", "predicted_rays", "conditioning",
    "timings", "law", "warnings",
}  # fmt: skip


def test_respond_json_keeps_every_key_and_adds_tension(capsys, tmp_path):
    path = tmp_path / "flip.json"
    path.write_text(dumps_array(triangle_array(True)))
    assert main(["respond", str(path), "--width", "40", "--depth", "12", "--json"]) == 0
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert OLD_KEYS <= set(d) and set(d) - OLD_KEYS == {"tension"}
    t = d["tension"]
    assert set(t) == {
        "contacts", "in_tension", "share", "max_tensile_force", "max_tensile_relative",
        "load_magnitude", "tolerance", "layers",
    }  # fmt: skip
    assert t["in_tension"] > 0 and t["layers"] == "all" and t["load_magnitude"] == 1.0
    assert "granstress: warning: " in err and "carry tension" in err
    assert main(["respond", str(path), "--width", "40", "--depth", "12"]) == 0
    text = capsys.readouterr().out
    assert f"contacts in tension: {t['in_tension']} of {t['contacts']}" in text
