"""The module's functions: shapes and dtypes in and out, configs, the typed exceptions."""

import numpy as np
import pytest

import charanim
from conftest import QUICK, shared


# ---- Shapes and dtypes --------------------------------------------------------------------------

def test_version_is_a_string():
    assert isinstance(charanim.__version__, str) and charanim.__version__.count(".") == 2


def test_extract_bgr_gives_an_alpha_of_the_picture_size(small_photo):
    alpha, report = charanim.extract(small_photo, QUICK)
    assert alpha.shape == small_photo.shape[:2] and alpha.dtype == np.uint8
    assert alpha.flags.c_contiguous and alpha.max() == 255
    assert report["input"] == {"path": "", "width": 96, "height": 96}
    assert report["area"] == int((alpha >= 128).sum())
    assert report["faces"]["read"] is False  # model "none"


def test_extract_bgra_takes_the_alpha_channel(tiny):
    alpha, report = charanim.extract(tiny)
    assert report["source"] == "alpha-channel"
    assert np.array_equal(alpha, tiny[:, :, 3])


def test_grey_and_single_channel_pictures_are_taken_as_grey(small_photo):
    import cv2

    grey = cv2.cvtColor(small_photo, cv2.COLOR_BGR2GRAY)
    as_bgr = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    expected, _ = charanim.extract(as_bgr, QUICK)
    assert np.array_equal(charanim.extract(grey, QUICK)[0], expected)
    assert np.array_equal(charanim.extract(grey[:, :, None], QUICK)[0], expected)


def test_a_view_gives_what_its_copy_gives(small_photo):
    flipped = small_photo[:, ::-1]  # not C-contiguous
    assert not flipped.flags.c_contiguous
    a, _ = charanim.extract(flipped, QUICK)
    b, _ = charanim.extract(np.ascontiguousarray(flipped), QUICK)
    assert np.array_equal(a, b)


def test_animate_bgr_gives_bgr_frames(small_photo):
    config = {**QUICK, "schedule": {"frames": 3}}
    frames, report = charanim.animate(small_photo, config)
    assert isinstance(frames, list) and len(frames) == 3 == report["frames"]
    for f in frames:
        assert f.shape == (96, 96, 3) and f.dtype == np.uint8 and f.flags.c_contiguous
    assert report["output"] == {"path": "", "format": "frames", "bytes": 0}
    assert report["version"] == charanim.__version__


def test_animate_keeps_a_pictures_own_transparency(tiny):
    frames, _ = charanim.animate(tiny, QUICK)
    assert [f.shape for f in frames] == [(64, 64, 4)] * 2
    assert np.array_equal(frames[0][:, :, 3], tiny[:, :, 3])  # frame 0 is the picture


def test_animate_on_a_colour_plate_is_opaque(tiny):
    frames, _ = charanim.animate(tiny, {**QUICK, "background": {"plate": "#336699"}})
    assert frames[0].shape == (64, 64, 3)
    assert tuple(frames[0][0, 0]) == (0x99, 0x66, 0x33)  # BGR


def test_frames_are_arrays_of_their_own(tiny):
    frames, _ = charanim.animate(tiny, QUICK)
    first = frames[0].copy()
    frames[1][:] = 0
    assert np.array_equal(frames[0], first)


def test_faces_of_a_portrait():
    picture = charanim.read_image(shared("portraits/matplotlib_grace_hopper.jpg"))
    faces = charanim.faces(picture)
    assert len(faces) >= 1
    face = faces[0]
    assert set(face) == {"score", "box", "landmarks", "yaw_estimate"}
    assert face["landmarks"].shape == (68, 2) and face["landmarks"].dtype == np.float64
    x, y, w, h = face["box"]
    assert w > 0 and h > 0
    inside = (face["landmarks"][:, 0] >= x - w / 2) & (face["landmarks"][:, 0] <= x + 1.5 * w)
    assert inside.all()


def test_no_faces_is_an_empty_list():
    assert charanim.faces(np.zeros((32, 32, 3), np.uint8)) == []
    assert charanim.faces(np.zeros((32, 32, 3), np.uint8), {"face": {"model_path": "none"}}) == []


def test_read_image_gives_bgr_or_bgra(tiny_png):
    image = charanim.read_image(tiny_png)
    assert image.shape == (64, 64, 4) and image.dtype == np.uint8


# ---- Configs ------------------------------------------------------------------------------------

def test_default_config_has_every_section():
    config = charanim.default_config()
    for key in ("read", "extract", "part", "face", "fit", "schedule", "writer", "seed"):
        assert key in config
    assert config["schedule"]["frames"] == 24 and config["seed"] == 1


def test_the_default_config_round_trips(tiny):
    a, _ = charanim.animate(tiny, {**charanim.default_config(), **QUICK})
    b, _ = charanim.animate(tiny, QUICK)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_numpy_values_and_paths_are_taken_as_python_values(tiny, tmp_path):
    config = {"schedule": {"frames": np.int64(2)}, "seed": np.uint64(1),
              "fit": {"ridge": np.float64(charanim.default_config()["fit"]["ridge"])},
              "face": {"model_path": "none"}, "flow_out": tmp_path / "d.flo"}
    a, _ = charanim.animate(tiny, config)
    b, _ = charanim.animate(tiny, QUICK)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert (tmp_path / "d.flo").stat().st_size > 0


# ---- Errors -------------------------------------------------------------------------------------

@pytest.mark.parametrize("cls, code", [(charanim.UsageError, 2), (charanim.InputError, 3),
                                       (charanim.NoCharacterError, 4)])
def test_error_classes_carry_the_exit_code(cls, code):
    assert issubclass(cls, charanim.Error) and cls.exit_code == code
    assert charanim.Error.exit_code == 1


@pytest.mark.parametrize("bad, says", [
    (np.zeros((0, 0, 3), np.uint8), "empty"),
    (np.zeros((0,), np.uint8), "empty"),
    (np.zeros((8, 8, 3), np.float32), "dtype is float32"),
    (np.zeros((8, 8, 3), np.uint16), "dtype is uint16"),
    (np.zeros((8, 8, 3), bool), "dtype is bool"),
    (np.zeros((8, 8, 2), np.uint8), "2 channels"),
    (np.zeros((8, 8, 5), np.uint8), "5 channels"),
    (np.zeros((8, 8, 3, 1), np.uint8), r"shape is \(8, 8, 3, 1\)"),
    ([[0, 1], [2, 3]], "not a numpy array"),
])
@pytest.mark.parametrize("call", [charanim.extract, charanim.animate, charanim.faces])
def test_bad_pictures_are_input_errors(call, bad, says):
    with pytest.raises(charanim.InputError, match=says) as e:
        call(bad)
    assert e.value.exit_code == 3


@pytest.mark.parametrize("config, says", [
    ({"fit": {"ridge": float("nan")}}, "'fit.ridge' must be a finite number, got nan"),
    ({"schedule": {"fps": float("inf")}}, "'schedule.fps' must be a finite number, got inf"),
    ({"schedule": {"framez": 3}}, "unknown key 'schedule.framez'"),
    ({"colour": "red"}, "unknown key 'colour'"),
    ({"schedule": {"frames": "4"}}, "'schedule.frames' must be a whole number"),
    ({"schedule": {"frames": 1}}, r"frames must be in \[2, 100000\], got 1"),
    ({"schedule": {"loop": "sideways"}}, "must be one of pingpong"),
    ({"seed": -1}, "'seed' must not be negative"),
    ({"schedule": []}, "'schedule' must be an object"),
    ({"schedule": {"frames": object()}}, "'schedule.frames' is a object"),
    ({1: 2}, "has a key that is not a string"),
    ([("seed", 1)], "must be a dict"),
])
def test_bad_configs_are_usage_errors(tiny, config, says):
    with pytest.raises(charanim.UsageError, match=says) as e:
        charanim.animate(tiny, config)
    assert e.value.exit_code == 2


def test_config_errors_come_before_picture_errors():
    with pytest.raises(charanim.UsageError):
        charanim.animate(np.zeros((0, 0, 3), np.uint8), {"schedule": {"framez": 3}})


def test_extract_checks_the_extract_and_face_sections(small_photo):
    with pytest.raises(charanim.UsageError, match="unknown key 'extract.sede'"):
        charanim.extract(small_photo, {"extract": {"sede": 1}})
    with pytest.raises(charanim.UsageError, match="working_size"):
        charanim.extract(small_photo, {"extract": {"working_size": -5}})


def test_pixel_limit_is_an_input_error(tiny):
    with pytest.raises(charanim.InputError, match="over the limit"):
        charanim.animate(tiny, {"read": {"max_pixels": 1000}})
    with pytest.raises(charanim.InputError, match="over the limit"):
        charanim.extract(tiny, {"read": {"max_pixels": 1000}})


def test_memory_budget_counts_the_frames_kept(tiny):
    with pytest.raises(charanim.InputError, match="fewer frames"):
        charanim.animate(tiny, {**QUICK, "memory": {"max_mb": 200},
                                "schedule": {"frames": 100000}})


@pytest.mark.parametrize("picture", [np.full((48, 48, 3), 128, np.uint8),
                                     np.zeros((48, 48, 4), np.uint8)])
def test_nothing_to_animate_is_a_no_character_error(picture):
    for call in (charanim.extract, charanim.animate):
        with pytest.raises(charanim.NoCharacterError) as e:
            call(picture, QUICK)
        assert e.value.exit_code == 4


def test_missing_files_are_input_errors(tmp_path, tiny):
    with pytest.raises(charanim.InputError, match="no such file"):
        charanim.read_image(tmp_path / "none.png")
    with pytest.raises(charanim.InputError, match="cannot read face model"):
        charanim.faces(tiny[:, :, :3], {"face": {"model_path": str(tmp_path / "none.dat")}})
    with pytest.raises(charanim.InputError):
        charanim.animate(tiny, QUICK, output=tmp_path / "no-folder" / "x.gif")


def test_an_unknown_output_extension_is_a_usage_error(tiny, tmp_path):
    with pytest.raises(charanim.UsageError):
        charanim.animate(tiny, QUICK, output=tmp_path / "x.bmp")
