"""The MERL ``.binary`` reader against references built from the format's documented formulas.

The file is written here byte by byte (the header, then red, green and blue
doubles, index φd + 180 (θd + 90 θh)), not with ``write_merl``, so that the
layout the reader assumes is checked on its own.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest

import brdffit
from brdffit.io import merl, read_instrument
from brdffit.report.show import _distinct, _drawn

SCALE = np.array([1.0, 1.15, 1.66]) / 1500.0
STRIDES = [(1, 5, 10), (3, 9, 18), (2, 3, 7), (89, 89, 179)]
FIELDS = ("theta_i", "phi_i", "theta_o", "phi_o", "values")


@pytest.fixture(scope="module")
def raw():
    """Raw file values (3, 90, 90, 180): random, with cells missing in one channel or all three."""
    rng = np.random.default_rng(7)
    values = rng.uniform(0.0, 3000.0, (3, 90, 90, 180))
    values[0][rng.random((90, 90, 180)) < 0.02] = -1.0  # red missing
    values[1][rng.random((90, 90, 180)) < 0.01] = -3.5  # green missing
    values[:, 40:43, 10:30, :] = -1.0  # a block of cells not measured
    values[:, ::89, ::89, ::179] = 1.0  # every cell of the stride (89, 89, 179) measured
    values[:, 0, 0, 0] = -0.0  # negative zero is not negative: measured
    return values


def write(path, raw_values, dims=(90, 90, 180)):
    path.write_bytes(struct.pack("<3i", *dims) + np.ascontiguousarray(raw_values, "<f8").tobytes())
    return path


@pytest.fixture(scope="module")
def path(raw, tmp_path_factory):
    return write(tmp_path_factory.mktemp("merl") / "random.binary", raw)


@pytest.fixture(scope="module")
def table(path):
    return merl.read_merl(path)


def reference(raw_values, stride, theta_max=None):
    """The samples of every ``stride`` cell from the module docstring's formulas, computed directly.

    Cell centres θh = ((i + ½)/90)² · 90°, θd = (j + ½)°, φd = (k + ½)°, φh = 0;
    d = (sin θd cos φd, sin θd sin φd, cos θd); ωi = R_y(θh) d and ωo = R_y(θh) (−dx, −dy, dz)
    (ωi mirrored about the half vector); kept where both z > 1e-9 and no channel is negative.
    """
    si, sj, sk = stride
    i, j, k = np.meshgrid(np.arange(0, 90, si), np.arange(0, 90, sj), np.arange(0, 180, sk), indexing="ij")
    theta_h = ((i + 0.5) / 90) ** 2 * (np.pi / 2)
    theta_d = (j + 0.5) / 90 * (np.pi / 2)
    phi_d = (k + 0.5) / 180 * np.pi
    dx, dy, dz = np.sin(theta_d) * np.cos(phi_d), np.sin(theta_d) * np.sin(phi_d), np.cos(theta_d)
    ct, st = np.cos(theta_h), np.sin(theta_h)
    wi = (ct * dx + st * dz, dy, -st * dx + ct * dz)
    wo = (-ct * dx + st * dz, -dy, st * dx + ct * dz)
    cells = raw_values[:, i, j, k]
    keep = (wi[2] > 1e-9) & (wo[2] > 1e-9) & np.all(cells >= 0, axis=0)
    out = {
        "theta_i": np.degrees(np.arccos(wi[2])),
        "phi_i": np.degrees(np.arctan2(wi[1], wi[0])) % 360.0,
        "theta_o": np.degrees(np.arccos(wo[2])),
        "phi_o": np.degrees(np.arctan2(wo[1], wo[0])) % 360.0,
    }
    if theta_max is not None:
        keep &= (out["theta_i"] <= theta_max) & (out["theta_o"] <= theta_max)
    out = {name: a[keep] for name, a in out.items()}
    out["values"] = (cells * SCALE[:, None, None, None])[:, keep].T
    return out


def straightforward(table, stride):
    """The conversion as the module's own helpers compute it, on the whole grid (no cache, no slabs)."""
    si, sj, sk = stride
    centres = [c[::si, ::sj, ::sk] for c in merl.cell_centres()]
    wi, wo = (w.reshape(-1, 3) for w in merl.directions_from_half_diff(*centres))
    rgb = table.rgb[::si, ::sj, ::sk].reshape(-1, 3)
    keep = (wi[:, 2] > 1e-9) & (wo[:, 2] > 1e-9) & np.all(np.isfinite(rgb), axis=1)

    def angles(w):
        return np.rad2deg(np.arccos(np.clip(w[:, 2], -1.0, 1.0))), np.mod(np.rad2deg(np.arctan2(w[:, 1], w[:, 0])), 360)

    (theta_i, phi_i), (theta_o, phi_o) = angles(wi[keep]), angles(wo[keep])
    return dict(theta_i=theta_i, phi_i=phi_i, theta_o=theta_o, phi_o=phi_o, values=rgb[keep])


def test_read_merl_is_the_raw_table_scaled(raw, path, table):
    expected = np.moveaxis(raw, 0, -1) * SCALE
    expected[np.moveaxis(raw, 0, -1) < 0] = np.nan
    np.testing.assert_array_equal(table.rgb, expected)  # NaN where the file's value is negative
    assert table.missing == np.count_nonzero(raw[0] < 0)
    assert table.source == str(path)


@pytest.mark.parametrize("stride", STRIDES)
def test_measurements_follow_the_documented_formulas(raw, path, stride):
    m = merl.read_merl_measurements(path, stride=stride)
    expected = reference(raw, stride)
    assert len(m) == len(expected["theta_i"]) > 0
    for name in FIELDS[:4]:
        np.testing.assert_allclose(getattr(m, name), expected[name], rtol=0, atol=1e-9, err_msg=name)
    np.testing.assert_array_equal(m.values, expected["values"])
    assert m.stderr is None and m.weight is None and m.values.shape == (len(m), 3)
    assert m.metadata == {
        "format": "merl",
        "converted_from": "random.binary",
        "stride": list(stride),
        "missing_cells": int(np.count_nonzero(raw[0] < 0)),
        "units": "linear RGB BRDF in 1/sr (MERL colour scales applied); angles in degrees",
    }


@pytest.mark.parametrize("stride", [(1, 5, 10), (2, 3, 7), (1, 2, 2)])
def test_every_path_gives_the_same_measurements_as_the_straightforward_computation(path, table, stride):
    expected = straightforward(table, stride)
    read = merl.read_merl_measurements(path, stride=stride)
    converted = merl.to_measurements(table, stride=stride)
    for m in (read, converted):
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(m, name), expected[name], err_msg=name)
        assert m.metadata == read.metadata and m.source == str(path)
    if stride == merl.DEFAULT_STRIDE:  # the CLI's reader
        cli = read_instrument(path, "merl")
        assert all(np.array_equal(getattr(cli, name), expected[name]) for name in FIELDS)


@pytest.mark.parametrize("theta_max", [45.0, 80.0])
def test_theta_max_leaves_out_the_directions_beyond_it(raw, path, table, theta_max):
    stride = (2, 3, 7)
    m = merl.read_merl_measurements(path, stride=stride, theta_max=theta_max)
    expected = reference(raw, stride, theta_max)
    assert len(m) == len(expected["theta_i"]) < len(merl.read_merl_measurements(path, stride=stride))
    assert m.theta_i.max() <= theta_max and m.theta_o.max() <= theta_max
    np.testing.assert_array_equal(m.values, expected["values"])
    converted = merl.to_measurements(table, stride=stride, theta_max=theta_max)
    assert all(np.array_equal(getattr(converted, name), getattr(m, name)) for name in FIELDS)


def test_missing_cells_are_left_out(raw, path):
    m = merl.read_merl_measurements(path, stride=(1, 1, 1))
    assert np.all(m.values >= 0)
    # a cell missing in green alone is left out, as one missing in every channel
    green_only = (raw[1] < 0) & (raw[0] >= 0) & (raw[2] >= 0)
    i, j, k = (int(a[0]) for a in np.nonzero(green_only[20:]))
    i += 20
    theta_h, theta_d, phi_d = ((i + 0.5) / 90) ** 2 * 90, j + 0.5, k + 0.5
    wi, wo = merl.directions_from_half_diff(*np.radians([theta_h, theta_d, phi_d]))
    assert wi[2] > 0 and wo[2] > 0
    near = np.abs(m.theta_i - np.degrees(np.arccos(wi[2]))) + np.abs(m.theta_o - np.degrees(np.arccos(wo[2])))
    phi = np.degrees(np.arctan2(wi[1], wi[0])) % 360
    assert not np.any((near < 1e-9) & (np.abs(m.phi_i - phi) < 1e-9))
    # negative zero is a measured value
    first = merl.read_merl_measurements(path, stride=(1, 1, 1))
    assert first.values[0].tolist() == [0.0, 0.0, 0.0] and np.signbit(first.values[0]).all()


def test_a_file_with_nothing_measured_says_so(tmp_path):
    empty = write(tmp_path / "empty.binary", np.full((3, 90, 90, 180), -1.0))
    with pytest.raises(ValueError, match="empty.binary: no measured cells left"):
        merl.read_merl_measurements(empty)
    assert merl.read_merl(empty).missing == merl.CELLS


def test_the_arrays_are_read_only_and_the_cache_cannot_be_written(path):
    m = merl.read_merl_measurements(path, stride=(89, 89, 179))  # every cell measured: the cached angles
    again = merl.read_merl_measurements(path, stride=(89, 89, 179))
    for name in FIELDS:
        array = getattr(m, name)
        assert not array.flags.writeable
        with pytest.raises(ValueError):
            array[...] = 0.0
    with pytest.raises(ValueError):
        m.theta_i.setflags(write=True)  # a view of the read-only cache stays read-only
    np.testing.assert_array_equal(again.theta_i, m.theta_i)
    # the public constructor still copies what it is given
    theta = np.array(m.theta_i)
    copied = brdffit.Measurements(theta, m.phi_i, m.theta_o, m.phi_o, m.values)
    assert not np.shares_memory(copied.theta_i, theta) and not np.shares_memory(copied.phi_i, m.phi_i)


@pytest.mark.parametrize("stride", [(0, 1, 1), (1, -2, 1)])
def test_bad_strides_are_refused(path, stride):
    with pytest.raises(ValueError, match=r"stride must be ≥ 1 in each axis"):
        merl.read_merl_measurements(path, stride=stride)


def cut_files():
    header = struct.pack("<3i", 90, 90, 180)
    size = 12 + 3 * 90 * 90 * 180 * 8
    tail = "a 90×90×180 MERL file has 34,992,012 (12-byte header + 3 × 1,458,000 doubles)"
    inf_at = 12 + 8 * 123
    return {
        "truncated": (lambda raw: raw[:-8], f"truncated: {size - 8:,} bytes, {tail}"),
        "short": (lambda raw: raw[:6], "not a MERL .binary file: 6 bytes, shorter than its 12-byte header"),
        "long": (lambda raw: raw + b"\0" * 8, f"too long: {size + 8:,} bytes, {tail}"),
        "dims": (
            lambda raw: struct.pack("<3i", 90, 90, 360) + raw[12:],
            "not a MERL .binary file: header dimensions (90, 90, 360), expected (90, 90, 180) (θh, θd, φd)",
        ),
        "nan": (lambda raw: header + raw[12:-8] + struct.pack("<d", np.nan), "contains NaN or infinite values"),
        "inf": (
            lambda raw: raw[:inf_at] + struct.pack("<d", -np.inf) + raw[inf_at + 8 :],
            "contains NaN or infinite values",
        ),
    }


@pytest.mark.parametrize("case", list(cut_files()))
def test_bad_files_give_the_same_messages(path, tmp_path, case):
    cut, message = cut_files()[case]
    bad = tmp_path / "bad.binary"
    bad.write_bytes(cut(path.read_bytes()))
    readers = [merl.read_merl, merl.read_merl_measurements]
    if case == "truncated":
        readers.append(lambda p: read_instrument(p, "merl"))  # the CLI's reader
    for read in readers:
        with pytest.raises(ValueError) as error:
            read(bad)
        assert str(error.value) == f"{bad}:0: {message}"


def test_huge_finite_values_are_not_taken_for_infinite_ones(tmp_path):
    values = np.full((3, 90, 90, 180), 1e308)  # their sum overflows; each is finite
    m = merl.read_merl_measurements(write(tmp_path / "huge.binary", values), stride=(9, 9, 18))
    np.testing.assert_array_equal(m.values, np.broadcast_to(1e308 * SCALE, m.values.shape))


@pytest.mark.parametrize("name", ["none.binary", None])
def test_unreadable_paths(tmp_path, name):
    target = tmp_path / name if name else tmp_path  # a file that is not there, a folder
    reason = "No such file or directory" if name else "Is a directory"
    for read in (merl.read_merl, merl.read_merl_measurements):
        with pytest.raises(ValueError) as error:
            read(target)
        assert str(error.value) == f"{target}:0: cannot read: {reason}"


def test_show_helpers():
    rng = np.random.default_rng(3)
    values = np.round(rng.uniform(0, 10, 5000), 1)
    values[:7] = np.nan
    values[7:9] = (-0.0, 0.0)
    assert _distinct(values.copy()) == len(np.unique(values))
    assert _distinct(np.array([])) == 0
    assert _drawn(10) is None
    for count in (5_001, 7_777, 1_000_000):
        picked = _drawn(count)
        assert len(picked) == 5_000 and picked[0] == 0 and picked[-1] == count - 1 and np.all(np.diff(picked) > 0)
