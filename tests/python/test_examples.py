"""The examples in examples/python run (with small settings) and produce what they promise."""
import importlib.util
import pathlib

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_contact_sheet(models, tmp_path):
    out = tmp_path / "sheet.png"
    load("contact_sheet").main(["--model", str(models / "suzanne.glb"), "--out", str(out), "--tile", "40x30",
                                "--spp", "1", "--scales", "0.005,0.02", "--freqs", "20,80"])
    assert out.stat().st_size > 1000


def test_measure_heights(models, capsys):
    status = load("measure_heights").main(["--model", str(models / "spot.glb"), "--rays", "20000"])
    text = capsys.readouterr().out
    assert "distribution" in text and "outside [r - H, r + H]: 0.000%" in text
    assert status == 0
