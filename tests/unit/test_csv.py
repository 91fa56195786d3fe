"""The measurement CSV reader: round trips and every kind of bad input."""

import numpy as np
import pytest

import brdffit
from brdffit import MeasurementFileError, Measurements, read_csv, write_csv

HEADER = "theta_i,phi_i,theta_o,phi_o,value,stderr\n"


def _write(tmp_path, text, name="m.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def test_round_trip_mono_with_metadata(tmp_path):
    m = Measurements(
        [10, 20.5],
        [0, 0],
        [15, 25],
        [180, 180],
        [1.5, 2.25],
        [0.1, 0.2],
        [1, 0.5],
        metadata={"model": "ggx", "params": {"alpha": 0.2}, "seed": 3, "note": "text: with colon"},
    )
    path = write_csv(m, tmp_path / "out.csv")
    back = read_csv(path)
    for name in ("theta_i", "phi_i", "theta_o", "phi_o", "values", "stderr", "weight"):
        np.testing.assert_array_equal(getattr(back, name), getattr(m, name))
    assert back.metadata == m.metadata
    assert back.source == str(path)


def test_round_trip_rgb_is_exact(tmp_path, rng):
    values = rng.random((5, 3)) * 1e-3
    m = Measurements(*(rng.uniform(0, 90, 5) for _ in range(4)), values, values * 0.01 + 1e-9)
    back = read_csv(write_csv(m, tmp_path / "rgb.csv"))
    assert back.channels == 3 and back.channel_names == ("r", "g", "b")
    np.testing.assert_array_equal(back.values, values)  # repr round-trips floats exactly


def test_comments_blank_lines_spaces_and_metadata(tmp_path):
    text = (
        "# free comment\n# key: 1.5\n\n theta_i , phi_i,theta_o,phi_o,value\n# inside comment\n0, 0, 10, 180, 0.5\n\n"
    )
    m = read_csv(_write(tmp_path, text))
    assert len(m) == 1 and m.metadata == {"key": 1.5} and m.stderr is None


def test_measurements_are_read_only(tmp_path):
    m = read_csv(_write(tmp_path, HEADER + "0,0,10,180,0.5,0.01\n"))
    with pytest.raises(ValueError):
        m.values[0] = 1.0


BAD = [
    ("", r"m\.csv:1: empty file: no header row"),
    ("# only a comment\n", r"m\.csv:1: empty file"),
    (HEADER, r"m\.csv:1: no data rows after the header"),
    ("theta_i,phi_i,theta_o,value\n1,2,3,4\n", r"m\.csv:1: missing column 'phi_o'"),
    ("theta_i,phi_i,theta_o,phi_o\n1,2,3,4\n", r"m\.csv:1: missing column 'value'"),
    ("theta_i,phi_i,theta_o,phi_o,r,g\n1,2,3,4,5,6\n", r"m\.csv:1: missing column 'b'"),
    ("theta_i,phi_i,theta_o,phi_o,value,colour\n", r"m\.csv:1:6: unknown column 'colour'"),
    ("theta_i,phi_i,theta_o,phi_o,value,value\n", r"m\.csv:1:6: duplicate column 'value'"),
    ("theta_i,phi_i,theta_o,phi_o,value,r,g,b\n", r"m\.csv:1:6: both 'value' and r,g,b"),
    ("theta_i,phi_i,theta_o,phi_o,r,g,b,stderr\n", r"m\.csv:1:8: RGB data needs stderr_r"),
    (HEADER + "0,0,10,180,abc,0.1\n", r"m\.csv:2:5: cannot read 'abc' as a number in column 'value'"),
    (HEADER + "0,0,10,180,,0.1\n", r"m\.csv:2:5: empty cell in column 'value'"),
    (HEADER + "0,0,10,180,0.5,0.1\n0,0,10,180,nan,0.1\n", r"m\.csv:3:5: nan is not finite in column 'value'"),
    (HEADER + "0,0,10,180,inf,0.1\n", r"m\.csv:2:5: inf is not finite"),
    (HEADER + "0,0,91,180,0.5,0.1\n", r"m\.csv:2:3: theta_o = 91 is outside \[0, 90\]"),
    (HEADER + "-1,0,10,180,0.5,0.1\n", r"m\.csv:2:1: theta_i = -1 is outside \[0, 90\]"),
    (HEADER + "0,0,10,180,0.5\n", r"m\.csv:2:6: ragged row: 5 cells, the header has 6"),
    (HEADER + "0,0,10,180,0.5,0.1,7\n", r"m\.csv:2:7: ragged row: 7 cells"),
    (HEADER + "0,0,10,180,0.5,0\n", r"m\.csv:2:6: stderr = 0 must be > 0"),
    ("theta_i,phi_i,theta_o,phi_o,value,weight\n0,0,10,180,0.5,-1\n", r"m\.csv:2:6: weight = -1 must be ≥ 0"),
]


@pytest.mark.parametrize("text,message", BAD)
def test_bad_input_names_file_line_and_column(tmp_path, text, message):
    with pytest.raises(MeasurementFileError, match=message) as info:
        read_csv(_write(tmp_path, text))
    assert "\n" not in str(info.value)


def test_missing_and_binary_files(tmp_path):
    with pytest.raises(MeasurementFileError, match="nope.csv:0: no such file"):
        read_csv(tmp_path / "nope.csv")
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(MeasurementFileError, match="not a UTF-8 text file"):
        read_csv(binary)


def test_writer_refuses_to_overwrite(tmp_path):
    m = read_csv(_write(tmp_path, HEADER + "0,0,10,180,0.5,0.01\n"))
    with pytest.raises(ValueError, match="refusing to overwrite the input"):
        write_csv(m, m.source, overwrite=True)
    target = write_csv(m, tmp_path / "copy.csv")
    with pytest.raises(ValueError, match="file exists"):
        write_csv(m, target)
    write_csv(m, target, overwrite=True)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.csv", "m.csv"]  # no temporary left


def test_instrument_import_of_the_starlink_file():
    from pathlib import Path

    path = Path(__file__).parent.parent / "data" / "starlink_chassis_brdf.csv"
    m = brdffit.read_instrument(path, "lumos")
    assert len(m) == 724 and m.channels == 1
    assert sorted(np.unique(m.theta_i)) == [5.0, 41.4, 60.0, 75.0]
    assert np.all((m.theta_o >= 0) & (m.theta_o <= 90))
    # the specular peak of each slice sits at the mirror direction, on the φo = φi + 180° side
    for theta in (5.0, 41.4, 60.0, 75.0):
        pick = m.theta_i == theta
        peak = np.argmax(m.values[pick])
        assert m.theta_o[pick][peak] == pytest.approx(theta, abs=1.0)
        assert np.mod(m.phi_o[pick][peak] - m.phi_i[pick][peak], 360) == pytest.approx(180)
    with pytest.raises(ValueError, match="unknown format 'scatter'"):
        brdffit.read_instrument(path, "scatter")


def test_instrument_reader_errors(tmp_path):
    path = _write(tmp_path, "# c\n10 0 -20 0 0.5\n10 0 abc 0 0.5\n", "inst.txt")
    with pytest.raises(MeasurementFileError, match=r"inst\.txt:3:3: cannot read 'abc'"):
        brdffit.read_instrument(path, "lumos")
    path = _write(tmp_path, "10 0 -20 0\n", "short.txt")
    with pytest.raises(MeasurementFileError, match=r"short\.txt:1:5: expected 5 columns"):
        brdffit.read_instrument(path, "lumos")


def test_the_fast_path_equals_the_line_by_line_reader(tmp_path, rng):
    """numpy's vectorised parse gives bit-identical arrays, columns and metadata to the cell-by-cell reader."""
    from brdffit.io.csv import _header, _read_fast, _read_lines

    n = 2000
    values = rng.lognormal(size=(n, 3)) * 10 ** rng.uniform(-8, 8, (n, 1))
    rows = "\n".join(
        ",".join(repr(float(v)) for v in row)
        for row in np.column_stack(
            [rng.uniform(0, 90, n), rng.uniform(0, 360, n), rng.uniform(0, 90, n), rng.uniform(-180, 180, n), values]
        )
    )
    text = f'# model: {{"name": "x"}}\n# a comment\n\ntheta_i, phi_i,theta_o,phi_o,r,g,b\n{rows}\n'
    path = tmp_path / "rgb.csv"
    path.write_text(text)
    lines = text.splitlines()
    fast = _read_fast(path)
    assert fast is not None
    start, header, columns, metadata, table, numbers = fast
    assert (start, header, columns, metadata) == _header(path, lines)
    slow_table, slow_numbers = _read_lines(path, lines, start, header)
    assert np.array_equal(table, slow_table) and np.array_equal(numbers, slow_numbers)
    assert metadata == {"model": {"name": "x"}}
    # a blank line and a comment among the rows: the line-by-line reader, with the same result
    odd = tmp_path / "odd.csv"
    odd.write_text(text + "   \n# tail\n")
    assert _read_fast(odd) is None
    np.testing.assert_array_equal(brdffit.read_csv(odd).values, brdffit.read_csv(path).values)


@pytest.mark.parametrize(
    "row",
    ["30,0,30,180,1 # inline", "30,0,30,180,nan", "30,0,95,180,1", "30,0,30,180", "30,0,30,180,1,", "30,0,30,180,0x1"],
)
def test_rows_the_fast_path_refuses_get_the_line_readers_error(tmp_path, row):
    """Any row numpy would read differently, or that breaks a rule, goes to the line-by-line reader's message."""
    from brdffit.io.csv import _read_fast

    text = f"theta_i,phi_i,theta_o,phi_o,value\n30,0,30,180,1\n{row}\n"
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert _read_fast(path) is None
    with pytest.raises(MeasurementFileError, match=r"bad\.csv:3:\d"):
        brdffit.read_csv(path)


def test_from_owned_arrays_keeps_a_readers_float64_arrays_and_copies_the_rest():
    """A reader's float64 ndarrays become read-only views, not copies; anything else is copied as by the constructor."""
    theta = np.array([10.0, 20.0])
    values = np.array([1.0, 2.0], dtype=np.float32)
    m = Measurements.from_owned_arrays(
        theta_i=theta, phi_i=[0.0, 0.0], theta_o=theta.copy(), phi_o=np.array([180.0, 180.0]), values=values
    )
    assert np.shares_memory(m.theta_i, theta) and not m.theta_i.flags.writeable
    assert m.values.dtype == np.float64 and not np.shares_memory(m.values, values)
    assert m.metadata == {} and m.stderr is None and m.weight is None
    # outside it, the constructor copies again
    assert not np.shares_memory(Measurements(theta, theta, theta, theta, theta).theta_i, theta)
    with pytest.raises(TypeError):
        Measurements.from_owned_arrays(theta, theta, theta, theta, theta)  # keyword-only


def test_both_readers_name_the_same_fields(tmp_path):
    """The fast and the line-by-line reader return the same named fields (and still unpack as a 6-tuple)."""
    from brdffit.io.csv import _read_fast, _read_text

    path = tmp_path / "mono.csv"
    path.write_text("# model: x\ntheta_i,phi_i,theta_o,phi_o,value\n30,0,30,180,1.5\n40,0,40,180,2.5\n")
    fast, text = _read_fast(path), _read_text(path)
    assert fast._fields == text._fields
    assert (fast.header_line, fast.header, fast.columns, fast.metadata) == (
        2,
        text.header,
        text.columns,
        {"model": "x"},
    )
    assert np.array_equal(fast.table, text.table) and np.array_equal(fast.line_numbers, [3, 4])
    start, header, columns, metadata, table, numbers = fast
    assert start == 2 and np.array_equal(numbers, text.line_numbers)
