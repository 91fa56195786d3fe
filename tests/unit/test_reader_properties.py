"""Any bytes give a result or the documented error: MERL ``.binary``, image-stack TOML and CLI configs.

The text formats and brdffit's CSV have their mutation test in
``tests/unit/test_formats.py``.  Here each reader gets valid input mutated by
hypothesis (bytes replaced, lines dropped or repeated, values of the wrong
type, truncation) and must either return its result, with finite angles in
range where it has angles, or raise its documented error: a ``ValueError``
whose message begins with the file's path.  At the CLI that is one line on
stderr and exit code 2.  The default run draws a few dozen examples; the
``slow`` variants draw more.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brdffit.cli import main
from brdffit.io.merl import DIMS, read_merl, to_measurements
from brdffit.svbrdf._stack import load_stack

FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
SLOW = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

STACK = """\
[sample]
width = 0.02

[camera]
position = [0.0, 0.0, 0.3]

[noise]
relative = 0.02
floor = 1e-4

[[image]]
file = "light0.exr"
light = { direction = [0.3, 0.0, 1.0], irradiance = 1.0 }

[[image]]
file = "light1.exr"
light = { position = [0.0, 0.2, 0.4], intensity = 2.0 }
"""

CONFIG = """\
[fit]
model = "ggx"
multistart = 5
retro_hole = 3.0
loss = "chi2"

[fit.options]
masking = "separable"

[fit.bounds]
alpha = [0.01, 0.9]
"""

# values of every TOML type, to put where another type belongs
WRONG_VALUES = ["1", "-2.5", "0", "nan", "inf", '"text"', "true", "[1, 2]", "[]", "{ a = 1 }", "[[1], [2]]"]


@st.composite
def mutated_toml(draw, text: str) -> bytes:
    """``text`` with its lines dropped, repeated or re-valued, then a few bytes replaced or the end cut."""
    lines = text.splitlines()
    for _ in range(draw(st.integers(0, 3))):
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["drop", "repeat", "revalue"]))
        if action == "drop":
            del lines[k]
        elif action == "repeat":
            lines.insert(k, lines[k])
        elif "=" in lines[k]:
            key = lines[k].split("=")[0]
            lines[k] = f"{key}= {draw(st.sampled_from(WRONG_VALUES))}"
        if not lines:
            lines = [""]
    raw = bytearray("\n".join(lines).encode())
    for _ in range(draw(st.integers(0, 2))):
        where = draw(st.integers(0, max(len(raw) - 1, 0)))
        raw[where : where + draw(st.integers(0, 2))] = draw(st.binary(max_size=2))
    if draw(st.booleans()):
        raw = raw[: draw(st.integers(0, len(raw)))]
    return bytes(raw)


def _check_stack(tmp_path, raw: bytes):
    path = tmp_path / "stack.toml"
    path.write_bytes(raw)
    try:
        stack = load_stack(path)
    except ValueError as error:
        assert str(error).startswith(str(path)), str(error)
    else:
        assert stack.width > 0 and len(stack.files) == len(stack.lights) >= 2


@FAST
@given(raw=mutated_toml(STACK))
def test_any_stack_file_gives_a_stack_or_an_error_naming_it(tmp_path, raw):
    _check_stack(tmp_path, raw)


@pytest.mark.slow
@SLOW
@given(raw=mutated_toml(STACK))
def test_any_stack_file_gives_a_stack_or_an_error_naming_it_many(tmp_path, raw):
    _check_stack(tmp_path, raw)


def _check_config(tmp_path, capsys, raw: bytes):
    """``brdffit fit`` with the config: its values are checked before the data file is read, so a
    config that is wrong fails on the config, and one that is right reaches the missing data file."""
    path = tmp_path / "fit.toml"
    path.write_bytes(raw)
    missing = tmp_path / "no_such_data.csv"
    capsys.readouterr()
    try:
        code = main(["fit", str(missing), "--config", str(path), "--quiet"])
    except SystemExit as exit_:  # argparse rejects a value: its one-line message, exit 2
        code = exit_.code
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    assert err.count("\n") == 0 and (str(path) in err or str(missing) in err or "brdffit" in err), err


def _check_config_values(tmp_path, raw: bytes):
    """The config's values reach ``brdffit fit`` as the types its options declare, or it is refused."""
    from brdffit.cli._main import _config_defaults, build_parser

    path = tmp_path / "fit.toml"
    path.write_bytes(raw)
    try:
        defaults = _config_defaults(path, "fit")
    except ValueError as error:
        assert str(error).startswith(str(path)), str(error)
        return
    try:
        args = build_parser({"fit": defaults}, only="fit").parse_args(["fit", "data.csv"])
    except SystemExit as exit_:
        assert exit_.code == 2
        return
    for name in ("multistart", "retro_hole", "theta_max", "max_steps"):
        value = getattr(args, name)
        assert value is None or (isinstance(value, (int, float)) and not isinstance(value, bool)), (name, value)
    assert isinstance(args.model, (str, type(None))) and isinstance(args.loss, (str, type(None)))
    for name in ("fix", "init", "bound", "option"):
        assert all(isinstance(item, str) for item in getattr(args, name) or []), (name, getattr(args, name))


@FAST
@given(raw=mutated_toml(CONFIG))
def test_any_config_gives_its_defaults_or_a_one_line_error(tmp_path, capsys, raw):
    _check_config(tmp_path, capsys, raw)
    _check_config_values(tmp_path, raw)


@pytest.mark.slow
@SLOW
@given(raw=mutated_toml(CONFIG))
def test_any_config_gives_its_defaults_or_a_one_line_error_many(tmp_path, capsys, raw):
    _check_config(tmp_path, capsys, raw)
    _check_config_values(tmp_path, raw)


@pytest.fixture(scope="module")
def merl_bytes() -> bytes:
    rng = np.random.default_rng(0)
    values = rng.uniform(0.0, 2.0, 3 * int(np.prod(DIMS)))
    return struct.pack("<3i", *DIMS) + values.astype("<f8").tobytes()


@st.composite
def merl_mutation(draw):
    """(offset, replacement, cut): bytes replaced at an offset (the header more often), and where the file ends."""
    offset = draw(st.one_of(st.integers(0, 11), st.integers(12, 12 + 8 * 3 * int(np.prod(DIMS)) - 8)))
    replacement = draw(
        st.one_of(
            st.binary(min_size=1, max_size=8),
            st.sampled_from([struct.pack("<d", v) for v in (np.nan, np.inf, -1.0, 1e300)]),
            st.sampled_from([struct.pack("<i", v) for v in (0, -90, 91, 180, 2**31 - 1)]),
        )
    )
    cut = draw(st.one_of(st.none(), st.integers(0, 12 + 8 * 3 * int(np.prod(DIMS)))))
    return offset, replacement, cut


def _check_merl(tmp_path, merl_bytes, mutation):
    offset, replacement, cut = mutation
    raw = bytearray(merl_bytes)
    raw[offset : offset + len(replacement)] = replacement
    raw = raw[: len(merl_bytes)] if cut is None else raw[:cut]
    path = tmp_path / "m.binary"
    path.write_bytes(bytes(raw))
    try:
        table = read_merl(path)
    except ValueError as error:
        assert str(error).startswith(str(path)), str(error)
        return
    m = to_measurements(table, stride=(15, 15, 30))
    assert np.all(np.isfinite(m.values)) and len(m) > 0
    for name in ("theta_i", "theta_o"):
        angles = getattr(m, name)
        assert np.all(np.isfinite(angles) & (angles >= 0) & (angles <= 90))


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=merl_mutation())
def test_any_merl_file_gives_a_table_or_an_error_naming_it(tmp_path, merl_bytes, mutation):
    _check_merl(tmp_path, merl_bytes, mutation)


@pytest.mark.slow
@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutation=merl_mutation())
def test_any_merl_file_gives_a_table_or_an_error_naming_it_many(tmp_path, merl_bytes, mutation):
    _check_merl(tmp_path, merl_bytes, mutation)
