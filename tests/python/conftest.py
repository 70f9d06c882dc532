"""Fixtures of the Python module's tests: the pictures, the CLI and a small character.

ctest passes the paths in the environment (tests/python/CMakeLists.txt); run by hand, from the
source tree with PYTHONPATH=build/python, they default to the build folder the module is in
and to the test-data folder ../shared/data beside the source tree.
"""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import charanim

SOURCE = pathlib.Path(__file__).resolve().parents[2]
BUILD = pathlib.Path(charanim.__file__).resolve().parents[1]


def _path(variable, default):
    return pathlib.Path(os.environ.get(variable) or default)


SHARED_DATA = _path("CHARANIM_SHARED_DATA", SOURCE.parent / "shared" / "data")
CLI = _path("CHARANIM_CLI", BUILD / "charanim")
EXAMPLE = _path("CHARANIM_EXAMPLE_PICTURE", BUILD / "example" / "cartoon.png")
LAYER = _path("CHARANIM_CARTOON_LAYER", BUILD / "example" / "cartoon_character.png")

# A quick run: two frames, no face model (a drawn character has no face dlib reads).
QUICK = {"schedule": {"frames": 2}, "face": {"model_path": "none"}}


def need(path):
    if not path.exists():
        pytest.skip(f"{path} is missing")
    return path


def shared(relative):
    """A picture of the test-data folder; the test is skipped without it."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"no test-data folder {SHARED_DATA}")
    return need(SHARED_DATA / relative)


def run_cli(*args, check=True):
    return subprocess.run([str(need(CLI)), *map(str, args)], capture_output=True, text=True,
                          check=check)


def shrink(image, side):
    """`image` scaled to side × side by area averaging (alpha included)."""
    import cv2

    return cv2.resize(image, (side, side), interpolation=cv2.INTER_AREA)


@pytest.fixture(scope="session")
def tiny():
    """The example's character on its transparent layer, 64 × 64 BGRA: a run takes a tenth of a
    second, its matte is the alpha channel."""
    return shrink(charanim.read_image(need(LAYER)), 64)


@pytest.fixture(scope="session")
def tiny_png(tiny, tmp_path_factory):
    import cv2

    path = tmp_path_factory.mktemp("tiny") / "tiny.png"
    cv2.imwrite(str(path), tiny)
    assert np.array_equal(charanim.read_image(path), tiny)
    return path


@pytest.fixture(scope="session")
def small_photo():
    """The example picture (no alpha: the extraction runs), 96 × 96 BGR."""
    return shrink(charanim.read_image(need(EXAMPLE)), 96)
