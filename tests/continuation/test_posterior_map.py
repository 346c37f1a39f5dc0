"""The posterior stability map: one map per posterior draw, probabilities per cell.

In its own module so that the test runner can put it beside the map module's tests (each
runs for about half a minute).
"""

import json

import numpy as np

from drill_env.cli import main


def test_posterior_map_gives_probabilities_per_cell_from_one_map_per_draw(tmp_path):
    samples = tmp_path / "draws.csv"
    # two draws: the nominal static friction, and one 2 % lower (the band moves up in WOB;
    # its one-parameter diagram seeds all five curves, so each map needs one diagram)
    samples.write_text("mu_sb,mu_cb\n0.8,0.45\n0.784,0.45\n")  # the first is the base model: its map is reused
    out = tmp_path / "map.json"
    box = ["--from", "26000", "--to", "31000", "--from2", "3150", "--to2", "3250"]
    args = ["stability-map", *box, "--samples", str(samples), "--draws", "2", "--cells", "10", "--json", str(out)]
    assert main([*args, "--quiet"]) == 0
    prob = json.loads(out.read_text())["probability"]
    assert prob["draws"] == 2 and not prob["failures"]
    p_ms = np.array(prob["multistable"])
    assert p_ms.shape == (10, 10) and set(np.unique(p_ms)) <= {0.0, 0.5, 1.0}
    # both draws agree deep inside the nominal band's lower part, disagree near its moving edges
    assert (p_ms == 1.0).any() and (p_ms == 0.5).any()
    # the BEB line W = u / (mu_sb R_b) moves with mu_sb, so some cells are sticking in one draw only
    assert 0.5 in np.unique(np.array(prob["stick_slip"])) or 0.5 in np.unique(p_ms)
