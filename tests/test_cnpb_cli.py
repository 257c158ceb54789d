"""league cnpb train|eval: a run resumes exactly, exports a planner that loads, bad input is
one line."""

import json

import torch

from league.cli import main
from league.cnpb import load_planner

TINY = ["--points", "40", "--batch-size", "16", "--hidden", "32,32", "--threads", "1", "--no-progress"]


def test_train_resume_is_exact_and_the_exported_planner_evaluates(tmp_path, capsys):
    straight, cut = tmp_path / "straight", tmp_path / "cut"
    assert main(["cnpb", "train", "--steps", "60", "--run-dir", str(straight), *TINY]) == 0
    assert main(["cnpb", "train", "--steps", "30", "--run-dir", str(cut), *TINY]) == 0
    assert main(["cnpb", "train", "--resume", "--steps", "60", "--run-dir", str(cut), *TINY]) == 0
    a, b = load_planner(straight), load_planner(cut)
    for (name, x), y in zip(a.state_dict().items(), b.state_dict().values()):
        torch.testing.assert_close(x, y, msg=name, rtol=0, atol=0)
    rows = (cut / "steps.csv").read_text().splitlines()
    assert rows[0].startswith("step,total") and [r.split(",")[0] for r in rows[1:]] == ["50"]
    assert main(["cnpb", "train", "--steps", "60", "--resume", "--run-dir", str(straight), *TINY,
                 "--export", str(tmp_path / "planner")]) == 0
    assert "wrote planner" in capsys.readouterr().out
    assert main(["cnpb", "eval", str(tmp_path / "planner"), "--problems", "32", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert 0.0 <= result["violation_rate"] <= 1.0 and result["duration_mean_s"] > 0


def test_bad_input_is_one_line(tmp_path, capsys):
    assert main(["cnpb", "eval", str(tmp_path)]) == 2
    assert "neither a CNP-B planner" in capsys.readouterr().err
    assert main(["cnpb", "train", "--resume", "--run-dir", str(tmp_path / "none"), *TINY]) == 2
    err = capsys.readouterr().err
    assert "no cnpb.json" in err and len(err.strip().splitlines()) == 1
    (tmp_path / "p").mkdir()
    (tmp_path / "p" / "planner.json").write_text('{"planner": {}, "weights": {"file": "planner.safetensors", "sha256": "0"}}')
    (tmp_path / "p" / "planner.safetensors").write_bytes(b"not a safetensors file")
    assert main(["cnpb", "eval", str(tmp_path / "p")]) == 2
    assert "corrupted" in capsys.readouterr().err


def test_the_shipped_planner_evaluates_by_name_wherever_the_package_is(tmp_path, capsys, monkeypatch):
    from controllers.cnpb.shipped import SHIPPED_DIR

    monkeypatch.chdir(tmp_path)  # no controllers/cnpb/planner below the working folder
    assert main(["cnpb", "eval", "shipped", "--problems", "16", "--json"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    assert main(["cnpb", "eval", str(SHIPPED_DIR), "--problems", "16", "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == by_name
    assert by_name["violation_rate"] == 0.0  # the shipped planner's plans keep every constraint
