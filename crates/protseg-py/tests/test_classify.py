"""protseg.train_actions and protseg.predict_actions: what `protseg classify` prints."""

import pytest

import protseg
from conftest import first_frames


def test_the_same_predictions_as_the_command(tmp_path, cli):
    runs = {}
    for name in ["walk", "wave", "clap"]:
        frames = first_frames(name, 12, tmp_path)
        runs[name] = protseg.segment(frames, out=tmp_path / f"run-{name}").out
    labels = tmp_path / "labels.csv"
    labels.write_text("run,action\n" + "".join(f"run-{n},{n}\n" for n in runs))
    model = tmp_path / "model.json"
    assert protseg.train_actions(labels, model, up="z", states=3) == ["clap", "walk", "wave"]
    got = protseg.predict_actions(list(runs.values()), model, up="z")
    assert [action for _, action, _ in got] == list(runs)
    printed = cli("classify", "predict", "--model", model, "--up", "z", *runs.values()).stdout
    for (run, action, score), line in zip(got, printed.splitlines()[1:]):
        assert line.split(",")[:2] == [run, action]
        assert float(line.split(",")[2]) == pytest.approx(score, abs=1e-6)
    with pytest.raises(ValueError, match="force=True|--force"):
        protseg.train_actions(labels, model, up="z")
    with pytest.raises(ValueError, match="up"):
        protseg.predict_actions(list(runs.values()), model, up="w")
