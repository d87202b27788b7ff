"""Sine, cosine, tangent and exp built from + - * / and sqrt only, so that every IEEE-754
machine computes the very same bits (the C library's sin, cos, exp and pow may round
differently in the last bit from one platform to the next).

Angles are in turns (1 turn = 2 pi radians), the unit the game already works in: headings
are drawn as a random fraction of a turn and the lights advance by fractions of a turn per
tick. In turns the range reduction is exact: 4 t minus its nearest integer is computed without
rounding, which leaves an angle of at most an eighth of a turn and its quadrant. On that range
a Taylor polynomial in r = 4 t - n, with the coefficients (pi/2)^k / k! rounded to doubles,
is accurate to about an ulp; the polynomial needs no table and no platform function, and every
step of it is an IEEE operation. Rational unit vectors and tabulated angles were the other
choices: both would quantise headings and light paths, and a table still has to come from
somewhere.

Error bounds (docs/determinism.md gives the measurements; tests/test_detmath.py checks them):
    sin_turns, cos_turns: within 2e-16 (absolute) of the exact sin(2 pi t), cos(2 pi t), and
        within 1.5 ulp of it relative to the result away from its zeros;
    exp: within 1.5 ulp of the exact e^x for -708 <= x <= 709.
The radian forms (sin, cos, tan) first divide by 2 pi (one correctly rounded division), so they
inherit that rounding: fine for configured angles, never used on state.
"""

from __future__ import annotations

import math

TAU = 6.283185307179586  # 2 pi rounded to a double (the same as math.tau)

# The rules for the modules whose numbers reach the state or the frame description (GUARDED),
# written once, with the reasons; tests/test_detmath_guard.py walks their syntax trees and
# fails on anything else. IEEE 754 requires + - * / and sqrt to be correctly rounded, and
# CPython performs each Python-level operation as one such C operation.
GUARDED = (
    "dodgeshade/sim",
    "dodgeshade/inputs",
    "dodgeshade/frame/builder.py",
    "dodgeshade/frame/shadows.py",
    "dodgeshade/frame/shadow_faces.py",
    "dodgeshade/frame/curved.py",
)
GUARDED_FUNCTIONS = {
    "dodgeshade/frame/description.py": ("look_at", "perspective", "translate_yaw_scale", "_unit", "_cross", "_dot")
}
ALLOWED_MATH = {
    "sqrt": "correctly rounded, by IEEE 754 and by every C library",
    "floor": "exact: the result is representable, so every library returns it",
    "ceil": "exact, as floor",
    "trunc": "exact, as floor",
    "fabs": "exact",
    "copysign": "exact",
    "fmod": "exact: x - n y is representable (float % uses it too)",
    "isfinite": "a test, no arithmetic",
    "isnan": "a test, no arithmetic",
    "isinf": "a test, no arithmetic",
    "factorial": "integer arithmetic, exact",
    "pi": "a constant",
    "tau": "a constant",
    "inf": "a constant",
    "nan": "a constant",
}
FORBIDDEN_MODULES = {
    "numpy": "its vector kernels may sum in another order or fuse multiply-adds from machine to machine",
    "random": "Python's generator is not the game's (state.rng, a PCG32 that checkpoints carry)",
    "cmath": "the C library's complex transcendentals",
    "statistics": "floating-point algorithms that change between Python versions",
    "colorsys": "the standard library's formulas to change (lights.hsv_to_rgb is ours)",
}
FORBIDDEN_BUILTINS = {
    "pow": "float powers go to the C library's pow()",
    "sum": "since Python 3.12 sum() of floats uses compensated summation: another result than 3.11's",
}
# `a ** b` is allowed only with integer literals on both sides: CPython hands any float power,
# even x ** 2, to the C library's pow(), whose last bit varies between libraries.
# `a @ b` (matrix product) is not allowed: numpy sends it to BLAS.
# Frame modules (builder, the description's matrix helpers) may use numpy only to hold numbers:
NUMPY_CONTAINERS = ("array", "stack", "eye", "zeros", "ndarray", "float64")

# sin(pi/2 r) = r * (S0 + S1 r^2 + ... + S8 r^16) and cos(pi/2 r) = C0 + C1 r^2 + ... + C8 r^16
# for |r| <= 1/2: the Taylor coefficients (pi/2)^k / k! with alternating signs, each rounded to
# the nearest double (tests/test_detmath.py recomputes them in 60-digit decimal arithmetic). The
# first term left out is below 1e-19.
SIN_COEFFICIENTS = (
    1.5707963267948966,
    -0.6459640975062463,
    0.07969262624616705,
    -0.004681754135318688,
    0.00016044118478735983,
    -3.598843235212085e-06,
    5.692172921967927e-08,
    -6.688035109811468e-10,
    6.0669357311061955e-12,
)
COS_COEFFICIENTS = (
    1.0,
    -1.2337005501361697,
    0.25366950790104803,
    -0.02086348076335296,
    0.0009192602748394266,
    -2.5202042373060607e-05,
    4.710874778818172e-07,
    -6.386603083791852e-09,
    6.565963114979473e-11,
)

# exp: x = k ln2 + r. LN2_HI keeps only the top 32 bits of ln 2, so k * LN2_HI is exact for
# any k that exp can meet; LN2_LO is the rest of ln 2, rounded.
INV_LN2 = 1.4426950408889634
LN2_HI = 0.6931471803691238
LN2_LO = 1.9082149292705877e-10
# e^r = 1 + r + r^2/2! + ... + r^13/13! for |r| <= ln2 / 2; the first term left out is below 5e-18.
EXP_COEFFICIENTS = tuple(1.0 / math.factorial(k) for k in range(14))  # 1/k!, each correctly rounded
EXP_MAX = 709.782712893384  # above: e^x overflows a double
EXP_MIN = -745.1332191019412  # below: e^x rounds to 0


def _reduce(t: float) -> tuple[float, int]:
    """4 t = n + r exactly, with n an integer and |r| <= 1/2; returns r and n mod 4."""
    q = 4.0 * t  # exact: a power of two
    n = round(q)
    return q - n, n % 4  # q - n is exact: it keeps the bits of q below the units


def _sin_poly(r: float) -> float:
    z = r * r
    s = SIN_COEFFICIENTS
    return r * (
        s[0] + z * (s[1] + z * (s[2] + z * (s[3] + z * (s[4] + z * (s[5] + z * (s[6] + z * (s[7] + z * s[8])))))))
    )


def _cos_poly(r: float) -> float:
    z = r * r
    c = COS_COEFFICIENTS
    return c[0] + z * (c[1] + z * (c[2] + z * (c[3] + z * (c[4] + z * (c[5] + z * (c[6] + z * (c[7] + z * c[8])))))))


def sincos_turns(t: float) -> tuple[float, float]:
    """(sin 2 pi t, cos 2 pi t) for a finite t."""
    r, quadrant = _reduce(t)
    s, c = _sin_poly(r), _cos_poly(r)
    if quadrant == 0:
        return s, c
    if quadrant == 1:
        return c, -s
    if quadrant == 2:
        return -s, -c
    return -c, s


def sin_turns(t: float) -> float:
    r, quadrant = _reduce(t)
    if quadrant == 0:
        return _sin_poly(r)
    if quadrant == 1:
        return _cos_poly(r)
    if quadrant == 2:
        return -_sin_poly(r)
    return -_cos_poly(r)


def cos_turns(t: float) -> float:
    r, quadrant = _reduce(t)
    if quadrant == 0:
        return _cos_poly(r)
    if quadrant == 1:
        return -_sin_poly(r)
    if quadrant == 2:
        return -_cos_poly(r)
    return _sin_poly(r)


def tan_turns(t: float) -> float:
    s, c = sincos_turns(t)
    return s / c


def sin(x: float) -> float:
    """sin of x radians (through x / 2 pi: see the module's note)."""
    return sin_turns(x / TAU)


def cos(x: float) -> float:
    return sincos_turns(x / TAU)[1]


def tan(x: float) -> float:
    return tan_turns(x / TAU)


def exp(x: float) -> float:
    """e^x; OverflowError above EXP_MAX, like math.exp."""
    if x != x:
        return x
    if x > EXP_MAX:
        raise OverflowError("exp overflow")
    if x < EXP_MIN:
        return 0.0
    k = round(x * INV_LN2)
    r = (x - k * LN2_HI) - k * LN2_LO  # x - k * LN2_HI is exact (Sterbenz), k * LN2_HI too
    e = EXP_COEFFICIENTS
    p = 1.0 + r * (
        e[1]
        + r
        * (
            e[2]
            + r
            * (
                e[3]
                + r
                * (
                    e[4]
                    + r
                    * (
                        e[5]
                        + r
                        * (
                            e[6]
                            + r * (e[7] + r * (e[8] + r * (e[9] + r * (e[10] + r * (e[11] + r * (e[12] + r * e[13]))))))
                        )
                    )
                )
            )
        )
    )
    return _scale(p, k)


def _scale(y: float, k: int) -> float:
    """y * 2^k; powers of two are built from integers, so every step but the last is exact."""
    if k >= 0:
        return y * float(1 << k) if k <= 1023 else y * float(1 << 1023) * float(1 << (k - 1023))
    if k >= -1022:
        return y / float(1 << -k)
    return y / float(1 << 1000) / float(1 << (-k - 1000))  # the last step rounds into the subnormals


def hypot(x: float, y: float) -> float:
    """sqrt(x^2 + y^2) by the IEEE operations alone (math.hypot's algorithm is CPython's own
    and has changed between versions). Game coordinates are far from overflow."""
    return math.sqrt(x * x + y * y)
