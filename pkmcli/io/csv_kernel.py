"""CSV rows of doubles compiled to machine code (numba): each double as the
shortest decimal that reads back as the same double, written as Python's
``repr`` writes it, byte for byte (tested against ``repr``).

The digits are those of Ryu (U. Adams, "Ryū: fast float-to-string
conversion", PLDI 2018): the double's rounding interval is scaled by a
power of ten with 128-bit fixed-point multipliers, and digits are removed
while the interval still holds a shorter decimal; where two decimals of the
shortest length are in it, the nearer one (ties to even) is taken, as
David Gay's ``dtoa`` does for ``repr``. The multipliers and the logarithms
are computed here once, with Python's integers, exactly.

The layout of ``repr``: scientific notation when the decimal point would
be more than 16 digits to the right of the first digit or 4 or more
digits to its left (``1e+16``, ``1e-05``, two exponent digits at least),
else positional with at least one digit after the point (``1000.0``,
``0.0001``); ``-0.0`` keeps its sign; NaN and infinities are empty cells.

A map's worker formats its rows here (a Python ``repr`` per cell costs
most of the writing). Import this module only where numba may be imported
(never on the path of ``pkm solve``). Self-contained, as every kernel
module (see :mod:`pkmcli.engine.kernels.kinematics`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Bits of the 128-bit multipliers (Ryu's DOUBLE_POW5_INV_BITCOUNT and
#: DOUBLE_POW5_BITCOUNT).
POW5_BITS = 125
#: Longest text of a double: ``-2.2250738585072014e-308``.
MAX_CELL = 24


def _split(v: int) -> tuple[int, int]:
    return v & (2**64 - 1), v >> 64


def _tables() -> tuple[np.ndarray, ...]:
    """Ryu's tables, exactly: (lo, hi) words of ⌊2^(L−1+125) / 5^q⌋ + 1
    and of 5^i scaled to 125 bits (L the bit length of the power of 5),
    the bit lengths of 5^e, ⌊log10 2^e⌋ and ⌊log10 5^e⌋."""
    inv = np.zeros((342, 2), dtype=np.uint64)
    pos = np.zeros((326, 2), dtype=np.uint64)
    for q in range(len(inv)):
        p = 5**q
        inv[q] = _split((1 << (p.bit_length() - 1 + POW5_BITS)) // p + 1)
    for i in range(len(pos)):
        p = 5**i
        shift = p.bit_length() - POW5_BITS
        pos[i] = _split(p >> shift if shift >= 0 else p << -shift)
    bits5 = np.array([(5**e).bit_length() for e in range(len(inv))], dtype=np.int64)
    log2 = np.array([len(str(2**e)) - 1 for e in range(1100)], dtype=np.int64)
    log5 = np.array([len(str(5**e)) - 1 for e in range(1100)], dtype=np.int64)
    return inv, pos, bits5, log2, log5


_POW5_INV, _POW5, _POW5_LEN, _LOG10_POW2, _LOG10_POW5 = _tables()
_POW10 = np.array([10**k for k in range(20)], dtype=np.uint64)

# numba mixes uint64 with int64 into float64: every constant is a uint64
_U0, _U1, _U2, _U4, _U5, _U10, _U100 = (np.uint64(v) for v in (0, 1, 2, 4, 5, 10, 100))
_U32, _U52, _U63, _U64 = np.uint64(32), np.uint64(52), np.uint64(63), np.uint64(64)
_LOW32 = np.uint64(0xFFFFFFFF)
_MANTISSA = np.uint64((1 << 52) - 1)
_EXPONENT = np.uint64(0x7FF)
_HIDDEN = np.uint64(1 << 52)


@njit(cache=True)
def _mul_hi_lo(a, b):
    """The 128-bit product of two uint64: (high word, low word)."""
    a0, a1 = a & _LOW32, a >> _U32
    b0, b1 = b & _LOW32, b >> _U32
    p00 = a0 * b0
    mid1 = a1 * b0 + (p00 >> _U32)
    mid2 = a0 * b1 + (mid1 & _LOW32)
    hi = a1 * b1 + (mid1 >> _U32) + (mid2 >> _U32)
    lo = (mid2 << _U32) | (p00 & _LOW32)
    return hi, lo


@njit(cache=True)
def _mul_shift(m, mul_lo, mul_hi, j):
    """⌊m · (mul_hi·2^64 + mul_lo) / 2^j⌋ for m < 2^55 and 64 < j < 128."""
    hi1, lo1 = _mul_hi_lo(m, mul_hi)
    hi0, _ = _mul_hi_lo(m, mul_lo)
    s = hi0 + lo1
    if s < hi0:
        hi1 += _U1
    dist = np.uint64(j - 64)
    return (hi1 << (_U64 - dist)) | (s >> dist)


@njit(cache=True)
def _pow5_factor(v):
    """How many times 5 divides v > 0."""
    count = 0
    while v % _U5 == _U0:
        v //= _U5
        count += 1
    return count


@njit(cache=True)
def _shortest(mantissa, exponent):
    """Ryu's digits of the finite, nonzero double with the IEEE fields
    ``mantissa`` and ``exponent`` (uint64): (d, e) with value d · 10^e and
    d the shortest that reads back, nearest, ties to even."""
    if exponent == _U0:
        e2 = 1 - 1023 - 52 - 2
        m2 = mantissa
    else:
        e2 = np.int64(exponent) - 1023 - 52 - 2
        m2 = _HIDDEN | mantissa
    accept = (m2 & _U1) == _U0
    mv = _U4 * m2
    mm_shift = _U1 if (mantissa != _U0 or exponent <= _U1) else _U0
    vm_zeros = False
    vr_zeros = False
    if e2 >= 0:
        q = _LOG10_POW2[e2] - (1 if e2 > 3 else 0)
        e10 = q
        k = POW5_BITS + _POW5_LEN[q] - 1
        i = -e2 + q + k
        lo, hi = _POW5_INV[q, 0], _POW5_INV[q, 1]
        vr = _mul_shift(mv, lo, hi, i)
        vp = _mul_shift(mv + _U2, lo, hi, i)
        vm = _mul_shift(mv - _U1 - mm_shift, lo, hi, i)
        if q <= 21:
            if mv % _U5 == _U0:
                vr_zeros = _pow5_factor(mv) >= q
            elif accept:
                vm_zeros = _pow5_factor(mv - _U1 - mm_shift) >= q
            elif _pow5_factor(mv + _U2) >= q:
                vp -= _U1
    else:
        q = _LOG10_POW5[-e2] - (1 if -e2 > 1 else 0)
        e10 = q + e2
        i = -e2 - q
        k = _POW5_LEN[i] - POW5_BITS
        j = q - k
        lo, hi = _POW5[i, 0], _POW5[i, 1]
        vr = _mul_shift(mv, lo, hi, j)
        vp = _mul_shift(mv + _U2, lo, hi, j)
        vm = _mul_shift(mv - _U1 - mm_shift, lo, hi, j)
        if q <= 1:
            vr_zeros = True
            if accept:
                vm_zeros = mm_shift == _U1
            else:
                vp -= _U1
        elif q < 63:
            vr_zeros = (mv & ((_U1 << np.uint64(q)) - _U1)) == _U0
    removed = 0
    last = _U0
    if vm_zeros or vr_zeros:  # the general case: exact ties are possible
        # digits go while the interval holds a shorter decimal, then while
        # its exact lower end still ends in 0 (Ryu's two loops in one: once
        # vp // 10 <= vm // 10, it stays so)
        while vp // _U10 > vm // _U10 or (vm_zeros and vm % _U10 == _U0):
            vm_zeros = vm_zeros and vm % _U10 == _U0
            vr_zeros = vr_zeros and last == _U0
            last = vr % _U10
            vr //= _U10
            vp //= _U10
            vm //= _U10
            removed += 1
        if vr_zeros and last == _U5 and vr % _U2 == _U0:
            last = _U4  # an exact half: to even
        up = (vr == vm and (not accept or not vm_zeros)) or last >= _U5
        out = vr + (_U1 if up else _U0)
    else:
        up = False
        if vp // _U100 > vm // _U100:
            up = vr % _U100 >= np.uint64(50)
            vr //= _U100
            vp //= _U100
            vm //= _U100
            removed += 2
        while vp // _U10 > vm // _U10:
            up = vr % _U10 >= _U5
            vr //= _U10
            vp //= _U10
            vm //= _U10
            removed += 1
        out = vr + (_U1 if (vr == vm or up) else _U0)
    exp10 = e10 + removed
    while out % _U10 == _U0:  # repr's digits end in a nonzero digit
        out //= _U10
        exp10 += 1
    return out, exp10


@njit(cache=True)
def _digits(buf, p, d, n):
    """Write the n decimal digits of d at buf[p:p + n]."""
    for k in range(n - 1, -1, -1):
        buf[p + k] = 48 + np.uint8(d % _U10)
        d //= _U10


@njit(cache=True)
def _write_double(buf, p, bits):
    """Write the double of IEEE ``bits`` (uint64) at buf[p:] as ``repr``
    writes it (nothing for NaN and infinities); the new end."""
    exponent = (bits >> _U52) & _EXPONENT
    if exponent == _EXPONENT:
        return p
    if bits >> _U63:
        buf[p] = 45  # -
        p += 1
    mantissa = bits & _MANTISSA
    if exponent == _U0 and mantissa == _U0:
        buf[p], buf[p + 1], buf[p + 2] = 48, 46, 48  # 0.0
        return p + 3
    d, e = _shortest(mantissa, exponent)
    n = 1
    while n < 20 and d >= _POW10[n]:
        n += 1
    point = n + e  # digits before the decimal point
    if point <= -4 or point > 16:  # 1.2345e-05
        _digits(buf, p + 1, d, n)
        buf[p] = buf[p + 1]
        p += 1
        if n > 1:
            buf[p] = 46
            p += n
        x = point - 1
        buf[p] = 101  # e
        buf[p + 1] = 45 if x < 0 else 43
        x = abs(x)
        w = 3 if x >= 100 else 2
        _digits(buf, p + 2, np.uint64(x), w)
        return p + 2 + w
    if point <= 0:  # 0.00123
        buf[p], buf[p + 1] = 48, 46
        p += 2
        for _ in range(-point):
            buf[p] = 48
            p += 1
        _digits(buf, p, d, n)
        return p + n
    if point < n:  # 12.345
        _digits(buf, p + 1, d, n)
        for k in range(point):
            buf[p + k] = buf[p + 1 + k]
        buf[p + point] = 46
        return p + n + 1
    _digits(buf, p, d, n)  # 12300.0
    p += n
    for _ in range(point - n):
        buf[p] = 48
        p += 1
    buf[p], buf[p + 1] = 46, 48
    return p + 2


@njit(cache=True)
def _rows(bits, layout, text, starts, out):
    """CSV rows into ``out`` (uint8, long enough); the length written.

    bits : (n, F) uint64, the doubles' IEEE bits. layout : (ncols,) per
    column, a column of ``bits`` (≥ 0) or −1 − t for text column t, whose
    cell of row r is text[starts[t·n + r]:starts[t·n + r + 1]] (UTF-8,
    quoted already)."""
    n = bits.shape[0]
    p = 0
    for r in range(n):
        for c in range(layout.shape[0]):
            if c:
                out[p] = 44  # ,
                p += 1
            j = layout[c]
            if j >= 0:
                p = _write_double(out, p, bits[r, j])
            else:
                k = (-1 - j) * n + r
                for s in range(starts[k], starts[k + 1]):
                    out[p] = text[s]
                    p += 1
        out[p] = 10  # \n
        p += 1
    return p


#: The compiled functions a caller runs (for checks of numba's cache).
KERNELS = (_rows,)


def double_text(values: np.ndarray) -> list[str]:
    """Each of the doubles ``values`` (any shape) as :func:`_write_double`
    writes it, in C order (for tests and small uses)."""
    flat = np.ascontiguousarray(values, dtype=np.float64).reshape(-1, 1)
    text = csv_rows(flat, [0], [])
    return text.split("\n")[:-1]


def csv_rows(values: np.ndarray, layout: list[int], texts: list[list[str]]) -> str:
    """CSV rows of n rows: ``values`` (n, F) doubles, ``texts`` T columns of
    n cells each (quoted as CSV needs already), ``layout`` per column an
    index into ``values``' columns (≥ 0) or −1 − t for ``texts[t]``."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    n, F = values.shape
    order = np.asarray(layout, dtype=np.int64).reshape(-1)
    if ((order >= F) | (order < -len(texts))).any() or any(len(t) != n for t in texts):
        raise ValueError(f"a layout of {F} double and {len(texts)} text columns of {n} rows: {order.tolist()}")
    cells = [cell.encode() for column in texts for cell in column]
    lengths = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
    starts = np.zeros(len(cells) + 1, dtype=np.int64)
    np.cumsum(lengths, out=starts[1:])
    # every double cell at its longest, a separator or line end per column, and the texts
    size = n * (int(np.count_nonzero(order >= 0)) * MAX_CELL + len(order)) + int(starts[-1])
    out = np.empty(size, dtype=np.uint8)
    end = _rows(values.view(np.uint64), order, np.frombuffer(b"".join(cells), dtype=np.uint8), starts, out)
    return out[:end].tobytes().decode("utf-8")
