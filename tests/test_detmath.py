"""dodgeshade.sim.detmath: its coefficients, its error bounds (against 50-digit decimal
arithmetic and against the C library), and its exact outputs, pinned."""

import hashlib
import math
import struct
from decimal import Decimal, localcontext

import pytest

from dodgeshade.sim import detmath
from dodgeshade.sim.rng import Pcg32

DIGITS = 50


def _arctan_inverse(n: int) -> Decimal:
    x = Decimal(1) / n
    total, term, k = x, x, 1
    while True:
        term *= -x * x
        k += 2
        if abs(term / k) < Decimal(10) ** -(DIGITS + 2):
            return total
        total += term / k


def _pi() -> Decimal:
    with localcontext() as ctx:
        ctx.prec = DIGITS + 5
        return +(4 * (4 * _arctan_inverse(5) - _arctan_inverse(239)))  # Machin's formula


PI = _pi()


def exact_sin_turns(t) -> Decimal:
    """sin(2 pi t) to about 45 digits, for the exact value of t (a double or a Decimal)."""
    with localcontext() as ctx:
        ctx.prec = DIGITS
        u = Decimal(t)
        u -= Decimal(round(u))
        x = 2 * PI * u
        total, term, k = x, x, 1
        while abs(term) > Decimal(10) ** -48:
            term *= -x * x / ((k + 1) * (k + 2))
            k += 2
            total += term
        return total


def exact_cos_turns(t: float) -> Decimal:
    with localcontext() as ctx:
        ctx.prec = DIGITS
        return exact_sin_turns(Decimal(t) + Decimal("0.25"))


def ulps(value: float, exact: Decimal) -> float:
    return float(abs(Decimal(value) - exact)) / math.ulp(float(exact))


def turns(count: int, seed: int) -> list[float]:
    rng = Pcg32(seed)
    values = [rng.random() for _ in range(count)]  # what the game draws headings from
    values += [k / 8 for k in range(-16, 17)] + [0.125 * (1 + 2**-40), 0.49999999999999994, 1e-12, -3e-9]
    values += [rng.uniform(-1000.0, 1000.0) for _ in range(count // 10)]  # light angles before reduction
    return values


def test_the_coefficients_are_the_nearest_doubles_to_the_taylor_coefficients():
    with localcontext() as ctx:
        ctx.prec = DIGITS
        half_pi = PI / 2
        for k, c in enumerate(detmath.SIN_COEFFICIENTS):
            n = 2 * k + 1
            assert c == float((-1) ** k * half_pi**n / math.factorial(n)), n
        for k, c in enumerate(detmath.COS_COEFFICIENTS):
            n = 2 * k
            assert c == float((-1) ** k * half_pi**n / math.factorial(n)), n
        ln2 = Decimal(2).ln()
        assert detmath.LN2_HI + detmath.LN2_LO == float(ln2)
        assert float(ln2 - Decimal(detmath.LN2_HI)) == detmath.LN2_LO
        assert int(detmath.LN2_HI * 2**32) == detmath.LN2_HI * 2**32  # 32 significant bits: k * LN2_HI is exact
        assert detmath.INV_LN2 == float(1 / ln2)
        assert detmath.TAU == float(2 * PI) == math.tau


def test_sine_and_cosine_are_within_a_documented_bound_of_the_exact_values():
    worst_abs = worst_ulps = 0.0
    for t in turns(3000, 11):
        s, c = detmath.sincos_turns(t)
        es, ec = exact_sin_turns(t), exact_cos_turns(t)
        worst_abs = max(worst_abs, float(abs(Decimal(s) - es)), float(abs(Decimal(c) - ec)))
        for value, exact in ((s, es), (c, ec)):
            if abs(exact) > 1e-40:  # not a zero at a quarter turn (where the decimal pi leaves ~1e-49)
                worst_ulps = max(worst_ulps, ulps(value, exact))
    assert worst_abs <= 2e-16
    assert worst_ulps <= 1.5


def test_sine_and_cosine_are_within_a_documented_bound_of_the_c_library():
    # The library's argument 2 pi t is itself rounded (up to 4.4e-16 near t = 1), so the bound is
    # absolute; both are within 2e-16 of the exact value, the library's error is its argument's.
    rng = Pcg32(12)
    worst = 0.0
    for _ in range(100_000):
        t = rng.random()
        s, c = detmath.sincos_turns(t)
        worst = max(worst, abs(s - math.sin(math.tau * t)), abs(c - math.cos(math.tau * t)))
    assert worst <= 1e-15
    for k in range(1, 200):  # small angles: relative agreement
        t = k * 1e-6
        assert abs(detmath.sin_turns(t) - math.sin(math.tau * t)) <= 2 * math.ulp(math.sin(math.tau * t))


def test_quarter_turns_are_exact_and_the_functions_agree():
    assert detmath.sincos_turns(0.0) == (0.0, 1.0)
    assert detmath.sincos_turns(0.25) == (1.0, 0.0)
    assert detmath.sincos_turns(0.5) == (0.0, -1.0)
    assert detmath.sincos_turns(-0.25) == (-1.0, 0.0)
    assert detmath.sincos_turns(3.0) == (0.0, 1.0)
    for t in turns(500, 13):
        s, c = detmath.sincos_turns(t)
        assert detmath.sin_turns(t) == s and detmath.cos_turns(t) == c
        if c:
            assert detmath.tan_turns(t) == s / c
        assert abs(s * s + c * c - 1.0) <= 4e-16


def test_radian_forms_go_through_turns():
    for x in (0.1, 1.0, -2.5, math.pi / 6):
        assert detmath.sin(x) == detmath.sin_turns(x / math.tau)
        assert detmath.cos(x) == detmath.cos_turns(x / math.tau)
        assert detmath.tan(x) == detmath.tan_turns(x / math.tau)
        assert abs(detmath.tan(x) - math.tan(x)) <= 4 * math.ulp(math.tan(x))


def test_exp_is_within_a_documented_bound_of_the_exact_value_and_of_the_c_library():
    rng = Pcg32(14)
    args = [rng.uniform(-708.0, 709.0) for _ in range(3000)] + [rng.uniform(-1.0, 1.0) for _ in range(3000)]
    args += [-1 / 15, -1 / 6, 0.0, 1e-300, -1e-17, 0.34657359027997264, -0.34657359027997264]
    worst_exact = worst_library = 0.0
    with localcontext() as ctx:
        ctx.prec = DIGITS
        for x in args:
            value = detmath.exp(x)
            worst_exact = max(worst_exact, ulps(value, Decimal(x).exp()))
            worst_library = max(worst_library, abs(value - math.exp(x)) / math.ulp(math.exp(x)))
    assert worst_exact <= 1.5
    assert worst_library <= 2.0


def test_exp_edges():
    assert detmath.exp(0.0) == 1.0
    assert detmath.exp(-800.0) == 0.0
    assert detmath.exp(detmath.EXP_MAX) == pytest.approx(math.exp(detmath.EXP_MAX), rel=1e-15)
    assert detmath.exp(-745.0) == 5e-324 and detmath.exp(-740.0) == pytest.approx(math.exp(-740.0), rel=0.02)
    assert math.isnan(detmath.exp(math.nan))
    with pytest.raises(OverflowError):
        detmath.exp(710.0)


def test_hypot_is_the_rounded_square_root_of_the_rounded_sum():
    for x, z in ((3.0, 4.0), (0.1, 0.2), (-1e-3, 7.5)):
        assert detmath.hypot(x, z) == math.sqrt(x * x + z * z)
    assert detmath.hypot(3.0, 4.0) == 5.0


# Exact outputs, made by this code and pinned: a change in any bit of them changes every replay.
PINNED_TURNS = (0.1, 0.123456789, 0.3, 0.7, -0.2, 12345.678, 1e-9, 0.49999999999999994)
PINNED = {
    detmath.sin_turns: (
        "0x1.2cf2304755a5ep-1",
        "0x1.6682e33636dc0p-1",
        "0x1.e6f0e13445500p-1",
        "-0x1.e6f0e134454ffp-1",
        "-0x1.e6f0e13445500p-1",
        "-0x1.cc7ed85aa7580p-1",
        "0x1.afc6f70213be5p-28",
        "0x1.921fb54442d18p-52",
    ),
    detmath.cos_turns: (
        "0x1.9e3779b97f4a8p-1",
        "0x1.6d8832e5981ecp-1",
        "-0x1.3c6ef372fe94ep-2",
        "-0x1.3c6ef372fe954p-2",
        "0x1.3c6ef372fe94ep-2",
        "-0x1.bf9b468956943p-2",
        "0x1.0000000000000p+0",
        "-0x1.0000000000000p+0",
    ),
    detmath.tan_turns: (
        "0x1.73fd61d9df543p-1",
        "0x1.f62a8274bea11p-1",
        "-0x1.89f188bdcd7b1p+1",
        "0x1.89f188bdcd7a9p+1",
        "-0x1.89f188bdcd7b1p+1",
        "0x1.075f202e4fe82p+1",
        "0x1.afc6f70213be5p-28",
        "-0x1.921fb54442d18p-52",
    ),
}
PINNED_EXP = {
    -1 / 15: "0x1.defac583c7dd4p-1",
    -1.0: "0x1.78b56362cef38p-2",
    0.5: "0x1.a61298e1e069cp+0",
    -20.0: "0x1.1b48655f37267p-29",
    3.0: "0x1.415e5bf6fb106p+4",
    -700.0: "0x1.14f2b0fb9307fp-1010",
}
SWEEP_DIGEST = "baf37e7a84b067206a9608ba5089ea3a"


@pytest.mark.parametrize("function", PINNED, ids=lambda f: f.__name__)
def test_pinned_outputs(function):
    assert tuple(float.hex(function(t)) for t in PINNED_TURNS) == PINNED[function]


def test_pinned_exp_outputs():
    assert {x: float.hex(detmath.exp(x)) for x in PINNED_EXP} == PINNED_EXP


def test_pinned_sweep():
    """10^5 arguments of sincos_turns and exp, digested: every output bit is pinned."""
    digest = hashlib.blake2b(digest_size=16)
    for k in range(100_000):
        s, c = detmath.sincos_turns(k / 65536.0 + k * 1e-7)
        digest.update(struct.pack("<3d", s, c, detmath.exp(-k / 1000.0)))
    assert digest.hexdigest() == SWEEP_DIGEST
