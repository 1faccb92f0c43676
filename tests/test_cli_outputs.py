"""Where the commands write: ``teachnet eval`` writes its JSON where asked, or under ``out/``.

Never next to the checkpoint (inside the installed package) as it used to.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from compliant_hand.cli import main

TESTSET = Path(__file__).parent / "data" / "teachnet_testset.npz"


def test_teachnet_eval_writes_where_asked_and_defaults_under_out(tmp_path, monkeypatch, capsys):
    pytest.importorskip("torch")
    pytest.importorskip("safetensors")
    from compliant_hand.vision.teachnet import SHIPPED

    weights = sorted(Path(SHIPPED).parent.iterdir())
    target = tmp_path / "results" / "eval.json"
    assert main(["teachnet", "eval", "--data", str(TESTSET), "--json", str(target)]) == 0
    data = json.loads(target.read_text())
    assert data["model"]["checkpoint"] == str(SHIPPED)  # the default checkpoint: the shipped weights
    assert data["split"] == "test" and data["model"]["frames"] > 0
    assert f"wrote {target}" in capsys.readouterr().out

    monkeypatch.chdir(tmp_path)
    assert main(["teachnet", "eval", "--data", str(TESTSET)]) == 0
    assert (tmp_path / "out" / "teachnet_eval.json").is_file()
    assert sorted(Path(SHIPPED).parent.iterdir()) == weights  # nothing written beside the weights
