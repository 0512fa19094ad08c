"""Dataset format: writer (resumable), validating loader (one error per defect), splits."""

import csv
import os
import shutil

import numpy as np
import pytest

from perception.data.augment import AUGMENT_PRESETS, AugmentConfig, augment
from perception.data.dataset import (
    ALL_COLUMNS,
    COLUMNS,
    OPTIONAL_COLUMNS,
    DatasetWriter,
    load_dataset,
    read_image,
)
from perception.data.splits import make_split, split_by_frame, split_by_sequence
from perception.errors import (
    DatasetNotFound,
    DatasetWriteError,
    ImageFileMissing,
    ImageFormatError,
    InvalidForceLabel,
    InvalidLabelField,
    LabelsColumnMissing,
    PerceptionError,
    SplitError,
)
from tests.perception.synthetic import disc_image


def _rewrite(root, edit):
    path = os.path.join(root, "labels.csv")
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    rows = edit(rows)
    with open(path, "w", newline="") as f:
        csv.writer(f).writerows(rows)


def _copy(tiny_dataset, tmp_path):
    dst = tmp_path / "copy"
    shutil.copytree(tiny_dataset, dst)
    return dst


def test_layout_and_loader(tiny_dataset):
    ds = load_dataset(tiny_dataset)
    assert len(ds) == 64
    assert len(ds.sequence_ids) == 8
    r = ds.records[5]
    assert r.path == f"{r.force_n:.2f}/{r.filename}"  # one folder per force value
    img = ds.image(5)
    assert img.shape == (48, 48, 3) and img.dtype == np.uint8
    with open(os.path.join(tiny_dataset, "labels.csv")) as f:
        header = f.readline().strip().split(",")
    assert header[: len(COLUMNS)] == list(COLUMNS)  # the study's columns first, in order
    assert header[len(COLUMNS) :] == list(OPTIONAL_COLUMNS)
    assert ds.manifest["meta"]["seed"] == 0
    assert ds.optional_columns == OPTIONAL_COLUMNS


def test_instrument_columns_roundtrip_and_link(tmp_path):
    img = np.full((16, 16, 3), 90, np.uint8)
    with DatasetWriter(tmp_path, image_size_px=16) as w:
        a = w.add(
            img,
            1.25,
            "s0",
            "endoscope",
            0.1,
            tool="left",
            tip_px=(3.5, 9.0),
            tip_px_per_m=900.0,
            depth_m=0.002,
        )
        b = w.add(
            img, 3.5, "s0", "endoscope", 0.1, tool="right", tip_visible=False, same_image_as=a
        )
        w.mark_complete("s0")
    ds = load_dataset(tmp_path)
    ra, rb = ds.records
    assert (ra.tool, ra.tip_u_px, ra.tip_v_px, ra.tip_visible, ra.tip_px_per_m, ra.depth_m) == (
        "left",
        3.5,
        9.0,
        True,
        900.0,
        0.002,
    )
    assert ra.has_tip and not rb.has_tip and not rb.tip_visible and np.isnan(rb.depth_m)
    assert ra.filename == "s0_endoscope_left_00000.png" and rb.path.startswith("3.50/")
    assert os.path.samefile(ds.image_path(0), ds.image_path(1)) or np.array_equal(
        ds.image(0), ds.image(1)
    )
    assert repr(a) == repr(ra) and repr(b) == repr(rb)  # repr: NaN fields compare equal


def test_legacy_labels_without_optional_columns_load(tiny_dataset, tmp_path):
    root = _copy(tiny_dataset, tmp_path)
    _rewrite(root, lambda rows: [row[: len(COLUMNS)] for row in rows])
    ds = load_dataset(root)
    assert ds.optional_columns == () and len(ds) == 64
    assert not ds.records[0].has_tip and ds.records[0].tip_visible and ds.records[0].tool == ""
    assert np.isnan(ds.depths_m).all()


@pytest.mark.parametrize(
    ("column", "bad"), [("tip_visible", "yes"), ("tip_u_px", "left"), ("depth_m", "inf")]
)
def test_bad_instrument_field(tiny_dataset, tmp_path, column, bad):
    root = _copy(tiny_dataset, tmp_path)

    def edit(rows):
        rows[2][list(ALL_COLUMNS).index(column)] = bad
        return rows

    _rewrite(root, edit)
    with pytest.raises(InvalidLabelField, match=column) as err:
        load_dataset(root)
    assert err.value.row == 3 and err.value.value == bad


def test_missing_column(tiny_dataset, tmp_path):
    root = _copy(tiny_dataset, tmp_path)
    _rewrite(root, lambda rows: [row[:1] + row[2:] for row in rows])  # drop force_n
    with pytest.raises(LabelsColumnMissing, match="force_n") as err:
        load_dataset(root)
    assert err.value.missing == ["force_n"]
    assert "required columns: filename, force_n, path" in str(err.value)


@pytest.mark.parametrize("bad", ["abc", "nan", "-1.0", ""])
def test_non_numeric_force(tiny_dataset, tmp_path, bad):
    root = _copy(tiny_dataset, tmp_path)

    def edit(rows):
        rows[3][1] = bad
        return rows

    _rewrite(root, edit)
    with pytest.raises(InvalidForceLabel, match="row 4") as err:
        load_dataset(root)
    assert err.value.value == bad


@pytest.mark.parametrize(
    "column,bad",
    [("t_s", "soon"), ("t_s", "inf"), ("sequence_id", ""), ("path", "/etc/passwd"), ("path", "")],
)
def test_malformed_other_fields(tiny_dataset, tmp_path, column, bad):
    root = _copy(tiny_dataset, tmp_path)

    def edit(rows):
        rows[2][COLUMNS.index(column)] = bad
        return rows

    _rewrite(root, edit)
    with pytest.raises(InvalidLabelField, match=f"row 3: {column}=") as err:
        load_dataset(root)
    assert (err.value.column, err.value.value, err.value.row) == (column, bad, 3)
    assert isinstance(err.value, PerceptionError)


def test_missing_image_file(tiny_dataset, tmp_path):
    root = _copy(tiny_dataset, tmp_path)
    ds = load_dataset(root)
    os.remove(os.path.join(root, ds.records[10].path))
    with pytest.raises(ImageFileMissing, match=ds.records[10].filename):
        load_dataset(root)


def test_missing_dataset(tmp_path):
    with pytest.raises(DatasetNotFound):
        load_dataset(tmp_path / "nothing")


def test_wrong_image_shape_and_dtype(tmp_path):
    import cv2

    gray = tmp_path / "gray.png"
    cv2.imwrite(str(gray), np.zeros((8, 8), np.uint8))
    with pytest.raises(ImageFormatError, match="uint8 of shape"):
        read_image(str(gray))
    deep = tmp_path / "deep.png"
    cv2.imwrite(str(deep), np.zeros((8, 8, 3), np.uint16))
    with pytest.raises(ImageFormatError, match="uint16"):
        read_image(str(deep))
    rgb = tmp_path / "rgb.png"
    cv2.imwrite(str(rgb), np.zeros((8, 8, 3), np.uint8))
    with pytest.raises(ImageFormatError, match=r"shape \(16, 16, 3\)"):
        read_image(str(rgb), expected_size_px=16)
    with DatasetWriter(tmp_path / "w", image_size_px=16) as w:
        with pytest.raises(ImageFormatError):
            w.add(np.zeros((16, 16, 3), np.float32), 1.0, "s", "frontal", 0.0)
        with pytest.raises(ImageFormatError):
            w.add(np.zeros((8, 8, 3), np.uint8), 1.0, "s", "frontal", 0.0)
        with pytest.raises(DatasetWriteError, match="force_n"):
            w.add(np.zeros((16, 16, 3), np.uint8), float("nan"), "s", "frontal", 0.0)


def test_writer_resume_keeps_complete_drops_partial(tmp_path):
    root = tmp_path / "resume"
    rng = np.random.default_rng(0)
    img = disc_image(1.0, 32, rng, "frontal")
    with DatasetWriter(root) as w:
        for k in range(3):
            w.add(img, 1.0 + k, "a", "frontal", k * 0.1)
        w.mark_complete("a")
        for k in range(2):
            w.add(img, 2.0, "b", "lateral", k * 0.1)  # interrupted: never marked complete
    assert len(load_dataset(root)) == 5
    partial = [r.path for r in load_dataset(root).records if r.sequence_id == "b"]
    with DatasetWriter(root) as w:
        assert w.complete_sequences == ["a"]
        assert w.is_complete("a") and not w.is_complete("b")
        with pytest.raises(DatasetWriteError, match="already complete"):
            w.add(img, 1.0, "a", "frontal", 9.0)
        w.add(img, 3.0, "b", "lateral", 0.0)
        w.mark_complete("b")
    ds = load_dataset(root)
    assert [r.sequence_id for r in ds.records] == ["a", "a", "a", "b"]
    assert all(not os.path.exists(os.path.join(root, p)) for p in partial)
    with DatasetWriter(root) as w:  # everything complete: nothing dropped, appends
        w.add(img, 0.5, "c", "oblique", 0.0)
        w.mark_complete("c")
    assert len(load_dataset(root)) == 5


def test_sequence_split_never_leaks(tiny_dataset):
    ds = load_dataset(tiny_dataset)
    split = split_by_sequence(ds.records, seed=3)
    seq = [{ds.records[i].sequence_id for i in part} for part in split]
    assert not (seq[0] & seq[2]) and not (seq[0] & seq[1]) and not (seq[1] & seq[2])
    assert sorted(split.train + split.val + split.test) == list(range(64))
    assert [len(s) for s in seq] == [4, 2, 2]  # 8 sequences: round(1.6)=2 val, 2 test
    assert split == split_by_sequence(ds.records, seed=3)  # seeded
    assert split != split_by_sequence(ds.records, seed=4)


def test_frame_split(tiny_dataset):
    ds = load_dataset(tiny_dataset)
    split = split_by_frame(ds.records, seed=0)
    assert (len(split.train), len(split.val), len(split.test)) == (38, 13, 13)
    assert sorted(split.train + split.val + split.test) == list(range(64))
    with pytest.raises(SplitError, match="sequence, frame"):
        make_split(ds.records, "random")


def test_augment_seeded_and_bounded():
    rng_img = np.random.default_rng(0)
    img = disc_image(2.0, 48, rng_img, "frontal")
    cfg = AugmentConfig()
    a = augment(img, np.random.default_rng(5), cfg)
    b = augment(img, np.random.default_rng(5), cfg)
    c = augment(img, np.random.default_rng(6), cfg)
    assert a.shape == img.shape and a.dtype == np.uint8
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    none = AugmentConfig(0, 0, 0, 0, False, 0)
    assert np.array_equal(augment(img, np.random.default_rng(0), none), img)
    flip = AugmentConfig(0, 0, 0, 0, True, 0)  # flip only: the mirror image or the image
    outs = [augment(img, np.random.default_rng(s), flip) for s in range(12)]
    mirrored = [np.array_equal(o, img[:, ::-1]) for o in outs]
    assert all(m or np.array_equal(o, img) for m, o in zip(mirrored, outs, strict=True))
    assert 0 < sum(mirrored) < 12
    # rotation only: a marker 20 px right of the centre turns by at most 20 deg
    marker = np.zeros((65, 65, 3), np.uint8)
    marker[31:34, 51:54] = 255
    angles, shifts = [], []
    for s in range(10):
        out = augment(marker, np.random.default_rng(s), AugmentConfig(20, 0, 0, 0, False, 0))
        ys, xs = np.nonzero(out[..., 0])
        w = out[ys, xs, 0].astype(float)
        angles.append(
            np.degrees(np.arctan2(np.average(ys, weights=w) - 32, np.average(xs, weights=w) - 32))
        )
        out = augment(marker, np.random.default_rng(s), AugmentConfig(0, 0.2, 0, 0, False, 0))
        ys, xs = np.nonzero(out[..., 0])
        shifts.append(max(abs(xs.mean() - 52), abs(ys.mean() - 32)))
    assert max(map(abs, angles)) <= 20.5 and max(map(abs, angles)) > 5
    assert max(shifts) <= 0.2 * 65 + 0.5 and max(shifts) > 3
    # brightness only: mean scales within +-20 %
    bright = AugmentConfig(0, 0, 0, 0, False, 0.2)
    for s in range(10):
        ratio = augment(img, np.random.default_rng(s), bright).mean() / img.mean()
        assert 0.79 < ratio < 1.21


def test_rigid_preset_keeps_the_size_brightness_and_place_of_what_it_turns():
    """A centred bright disc keeps its area, its brightness and its centre under the rigid
    preset (rotation, mirror); the paper's zoom and gain change the first two."""
    img = np.zeros((65, 65, 3), np.uint8)
    yy, xx = np.mgrid[:65, :65]
    img[(yy - 32) ** 2 + (xx - 32) ** 2 <= 12**2] = 200
    for preset, keeps in (("rigid", True), ("paper", False)):
        areas, means = [], []
        for s in range(12):
            out = augment(img, np.random.default_rng(s), AUGMENT_PRESETS[preset])[..., 0]
            ys, xs = np.nonzero(out > 100)
            areas.append(len(ys) / np.count_nonzero(img[..., 0] > 100))
            means.append(out[(yy - 32) ** 2 + (xx - 32) ** 2 <= 8**2].mean() / 200)  # inside
            if keeps:
                assert abs(ys.mean() - 32) < 0.5 and abs(xs.mean() - 32) < 0.5
        assert (max(abs(np.array(areas) - 1)) < 0.03) == keeps, (preset, areas)
        assert (max(abs(np.array(means) - 1)) < 0.01) == keeps, (preset, means)


def test_gain_that_does_not_clip_keeps_the_shading_shape():
    """`brightness_clips=False` (the rigid-light preset) scales every pixel by one gain and
    stops it where the brightest pixel reaches 255; the paper's gain saturates highlights."""
    ramp = np.tile(np.linspace(40, 230, 64).astype(np.uint8)[None, :, None], (64, 1, 3))
    capped = AugmentConfig(0, 0, 0, 0, False, 0.4, brightness_clips=False)
    clipped = AugmentConfig(0, 0, 0, 0, False, 0.4)
    gains, saturated = [], 0
    for s in range(40):
        out = augment(ramp, np.random.default_rng(s), capped).astype(float)
        gain = out[0, -1, 0] / 230.0
        assert out.max() <= 255 and gain <= 255 / 230 + 1e-9
        assert np.allclose(out[0], ramp[0] * gain, atol=1.0)  # one gain (each value rounded)
        gains.append(gain)
        saturated += int((augment(ramp, np.random.default_rng(s), clipped) == 255).sum() > 3)
    assert min(gains) < 0.7 and max(gains) == pytest.approx(255 / 230, abs=0.003)
    assert saturated > 0  # the same draws clip under the paper's gain
    assert AUGMENT_PRESETS["rigid-light"].brightness_clips is False


def test_torch_dataset_resizes_scales_and_augments(tiny_dataset):
    import torch

    from perception.data.torch_data import FrameTensorDataset

    ds = load_dataset(tiny_dataset)
    plain = FrameTensorDataset(ds, [0, 9, 17], 32)
    x, y = plain[1]
    assert x.shape == (3, 32, 32) and x.dtype == torch.float32
    assert 0.0 <= float(x.min()) and float(x.max()) <= 1.0
    assert float(y) == pytest.approx(ds.records[9].force_n)
    a = FrameTensorDataset(ds, [0, 9, 17], 32, AugmentConfig(), seed=1)
    b = FrameTensorDataset(ds, [0, 9, 17], 32, AugmentConfig(), seed=1)
    xa, xb = a[1][0], b[1][0]
    assert torch.equal(xa, xb)  # seeded
    assert not torch.equal(xa, x)  # augmented
    assert not torch.equal(a[1][0], xa)  # a new draw on the next access
