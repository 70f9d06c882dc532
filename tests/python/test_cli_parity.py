"""The module gives what the CLI gives: its version, its defaults, its frames, files, reports
and messages."""

import json

import numpy as np
import pytest

import charanim
from conftest import QUICK, run_cli, shared

# Values away from the defaults in several stages (schedule, seed, fit, anchors, plate, LOESS).
CONFIG = {"schedule": {"frames": 5, "easing": "smooth", "loop": "forward"}, "seed": 7,
          "fit": {"kernels": 12}, "correspond": {"spacing": 5.0},
          "background": {"fill": "telea"}, "loess": {"bandwidth": 2.0}}

# A photo (GrabCut extraction, no face), a drawing with its own alpha and a face dlib reads (its
# head is the part), a photo of a toy: three ways through the pipeline.
PICTURES = ["masks/grabcut_teddy.jpg", "alpha/openclipart_blue_girl_dirk_struve.png",
            "portraits/mls_toy.jpg"]


def without_run_details(report):
    """A report without what differs between two runs of one job: times, file names."""
    report = dict(report)
    for key in ("timings_ms", "output"):
        report.pop(key)
    report["input"] = {k: v for k, v in report["input"].items() if k != "path"}
    return report


def test_version_is_the_clis():
    assert charanim.__version__ == run_cli("--version").stdout.strip()


def test_default_config_is_what_save_config_writes(tiny_png, tmp_path):
    run_cli("animate", tiny_png, "-o", tmp_path / "x.gif", "--save-config", tmp_path / "c.json",
            "-q")
    assert charanim.default_config() == json.loads((tmp_path / "c.json").read_text())


@pytest.mark.parametrize("picture", PICTURES)
def test_frames_are_the_clis_png_frames(picture, tmp_path):
    import cv2

    path = shared(picture)
    (tmp_path / "c.json").write_text(json.dumps(CONFIG))
    run_cli("animate", path, "-o", tmp_path / "f.png", "--config", tmp_path / "c.json",
            "--report", tmp_path / "r.json", "-q")
    frames, report = charanim.animate(cv2.imread(str(path), cv2.IMREAD_UNCHANGED), config=CONFIG)
    written = sorted(tmp_path.glob("f-*.png"))
    assert len(frames) == len(written) == 5
    for frame, file in zip(frames, written):
        expected = cv2.imread(str(file), cv2.IMREAD_UNCHANGED)
        assert frame.shape == expected.shape and np.array_equal(frame, expected), file.name
    cli_report = json.loads((tmp_path / "r.json").read_text())
    assert without_run_details(report) == without_run_details(cli_report)


@pytest.mark.parametrize("extension", ["gif", "webp"])
def test_output_file_is_the_clis_file(tiny, tiny_png, tmp_path, extension):
    (tmp_path / "c.json").write_text(json.dumps(QUICK))
    run_cli("animate", tiny_png, "-o", tmp_path / f"cli.{extension}", "--config",
            tmp_path / "c.json", "-q")
    report = charanim.animate(tiny, QUICK, output=tmp_path / f"py.{extension}")
    assert isinstance(report, dict)
    assert report["output"]["format"] == extension
    assert report["output"]["path"] == str(tmp_path / f"py.{extension}")
    py_bytes = (tmp_path / f"py.{extension}").read_bytes()
    assert report["output"]["bytes"] == len(py_bytes)
    assert py_bytes == (tmp_path / f"cli.{extension}").read_bytes()


def test_extract_gives_the_clis_matte_and_report(small_photo, tmp_path):
    import cv2

    cv2.imwrite(str(tmp_path / "in.png"), small_photo)
    (tmp_path / "c.json").write_text(json.dumps(QUICK))
    run_cli("extract", tmp_path / "in.png", "-o", tmp_path / "m.png", "--config",
            tmp_path / "c.json", "--report", tmp_path / "r.json", "-q")
    alpha, report = charanim.extract(small_photo, QUICK)
    assert np.array_equal(alpha, cv2.imread(str(tmp_path / "m.png"), cv2.IMREAD_UNCHANGED))
    cli_report = json.loads((tmp_path / "r.json").read_text())
    for r in (report, cli_report):
        r.pop("timings_ms")
        r["input"].pop("path")
    assert report == cli_report


@pytest.mark.parametrize("config", [{"schedule": {"framez": 3}}, {"seed": -1},
                                    {"schedule": {"frames": 1}}])
def test_config_messages_are_the_clis(tiny, tiny_png, tmp_path, config):
    (tmp_path / "c.json").write_text(json.dumps(config))
    cli = run_cli("animate", tiny_png, "-o", tmp_path / "x.gif", "--config", tmp_path / "c.json",
                  check=False)
    with pytest.raises(charanim.UsageError) as e:
        charanim.animate(tiny, config)
    assert cli.returncode == e.value.exit_code == 2
    assert cli.stderr.strip().endswith(str(e.value))


def test_no_character_message_is_the_clis(tmp_path):
    import cv2

    blank = np.full((48, 48, 3), 200, np.uint8)
    cv2.imwrite(str(tmp_path / "blank.png"), blank)
    cli = run_cli("animate", tmp_path / "blank.png", "-o", tmp_path / "x.gif", check=False)
    with pytest.raises(charanim.NoCharacterError) as e:
        charanim.animate(blank)
    assert cli.returncode == e.value.exit_code == 4
    assert cli.stderr.strip().endswith(str(e.value))
