"""PCG32 (O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient Statistically Good
Algorithms for Random Number Generation"), written out so that its whole state is two
integers that the state hash and checkpoints can carry exactly.
"""

from __future__ import annotations

MASK64 = (1 << 64) - 1
MULTIPLIER = 6364136223846793005


class Pcg32:
    __slots__ = ("state", "inc")

    def __init__(self, seed: int, stream: int = 54):
        self.state = 0
        self.inc = ((stream << 1) | 1) & MASK64
        self.next_u32()
        self.state = (self.state + seed) & MASK64
        self.next_u32()

    @classmethod
    def from_state(cls, state: int, inc: int) -> Pcg32:
        rng = cls.__new__(cls)
        rng.state = state
        rng.inc = inc
        return rng

    def copy(self) -> Pcg32:
        return Pcg32.from_state(self.state, self.inc)

    def next_u32(self) -> int:
        old = self.state
        self.state = (old * MULTIPLIER + self.inc) & MASK64
        xorshifted = (((old >> 18) ^ old) >> 27) & 0xFFFFFFFF
        rot = old >> 59
        return ((xorshifted >> rot) | (xorshifted << ((-rot) & 31))) & 0xFFFFFFFF

    def random(self) -> float:
        """A float in [0, 1) with 32 random bits."""
        return self.next_u32() * (1.0 / 4294967296.0)

    def uniform(self, lo: float, hi: float) -> float:
        return lo + (hi - lo) * self.random()

    def below(self, n: int) -> int:
        """An unbiased integer in [0, n), by rejection."""
        if not 0 < n <= 1 << 32:
            raise ValueError("n must be in 1..2**32")
        threshold = ((1 << 32) - n) % n
        while True:
            r = self.next_u32()
            if r >= threshold:
                return r % n
