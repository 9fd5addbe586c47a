"""The compiled CSV writer writes each double as Python's repr does, byte
for byte. The reference is CPython's repr itself: David Gay's dtoa in
mode 0, the shortest decimal that reads back as the same double, nearest
(ties to even), laid out by PyOS_double_to_string ('r' format)."""

import numpy as np
import pytest

pytest.importorskip("numba")

from pkmcli.io.csv_kernel import csv_rows, double_text  # noqa: E402


def _assert_repr(values):
    values = np.asarray(values, dtype=np.float64).ravel()
    expected = [repr(v) if np.isfinite(v) else "" for v in values.tolist()]
    got = double_text(values)
    differ = [(v, g, e) for v, g, e in zip(values.tolist(), got, expected) if g != e]
    assert not differ, f"{len(differ)} of {len(values)} differ, e.g. {differ[:5]}"


def test_random_bit_patterns():
    """Doubles uniform over their bit patterns: every exponent range, both
    signs, subnormals and non-finite values among them."""
    bits = np.random.default_rng(6).integers(0, 2**64, size=300_000, dtype=np.uint64)
    _assert_repr(bits.view(np.float64))


def test_every_exponent():
    """All 2047 exponents with the mantissas 0, 1, the largest and random
    ones: each of Ryu's multipliers and shifts."""
    rng = np.random.default_rng(7)
    exponents = np.arange(2047, dtype=np.uint64)
    mantissas = np.concatenate([np.array([0, 1, 2**52 - 1], dtype=np.uint64),
                                rng.integers(0, 2**52, 20, dtype=np.uint64)])
    bits = (exponents[:, None] << np.uint64(52)) | mantissas[None, :]
    _assert_repr(bits.view(np.float64))
    _assert_repr(-bits.view(np.float64))


def test_decimal_and_binary_boundaries():
    """Powers of ten and two and their neighbours (where the rounding
    interval is lopsided or a shorter decimal just fits), and the layout's
    switches: 1e16 is written 1e+16 and 1e15 positionally, 1e-05 but 0.0001."""
    p10 = 10.0 ** np.arange(-323, 309)
    p2 = np.ldexp(1.0, np.arange(-1074, 1024))
    for p in (p10, p2):
        _assert_repr(np.concatenate([p, np.nextafter(p, np.inf), np.nextafter(p, 0.0), -p]))
    _assert_repr([1e16, 1e15, 9999999999999998.0, 1e-4, 1e-5, 1.5e-5, 0.00011, 123456789012345678.0, 1e22, 1e23])


def test_short_decimals_and_exact_values():
    """Values a map writes (coordinates on a grid, stiffness of 1e5 N/m,
    compliance of 1e-6 m/N), integers beyond 2^53, short dyadic fractions
    (exact decimals: ties are possible), and the extremes."""
    rng = np.random.default_rng(8)
    _assert_repr(np.linspace(-0.3, 0.3, 41))
    _assert_repr(rng.standard_normal(100_000) * 10.0 ** rng.integers(-12, 12, 100_000))
    _assert_repr(rng.integers(0, 2**62, 100_000).astype(float))
    _assert_repr(rng.integers(-10**6, 10**6, 100_000) / 2.0 ** rng.integers(0, 30, 100_000))
    _assert_repr([0.0, -0.0, 0.1, 0.2, 0.1 + 0.2, 1 / 3, 4.35, 5e-324, 2.2250738585072014e-308,
                  2.225073858507201e-308, 1.7976931348623157e308, float("nan"), float("inf"), -float("inf")])


def test_rows_interleave_doubles_and_text():
    """Columns in the layout's order, text cells copied as given (UTF-8),
    empty cells for NaN."""
    values = np.array([[1.0, np.nan], [-2.5e-7, 3.0]])
    text = csv_rows(values, [1, -1, 0, -2], [["ok", "failed"], ["", "ünï ≥ 2"]])
    assert text == ",ok,1.0,\n3.0,failed,-2.5e-07,ünï ≥ 2\n"


def test_a_layout_outside_its_columns_is_refused():
    """The writer has no bounds checks: a layout naming a column that is not
    there is refused before it runs; a column named twice is written twice."""
    values = np.full((3, 1), -2.2250738585072014e-308)
    assert csv_rows(values, [0, 0, 0], []) == "-2.2250738585072014e-308,-2.2250738585072014e-308,-2.2250738585072014e-308\n" * 3
    for layout, texts in (([1], []), ([0, -1], []), ([0, -2], [["a"] * 3]), ([0, -1], [["a"] * 2])):
        with pytest.raises(ValueError):
            csv_rows(values, layout, texts)
