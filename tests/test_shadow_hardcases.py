"""The shadow hard cases (dodgeshade.accuracy.hardcases.shadow_cases), each drawn by GL and by
the reference imitating its maps, at 1 and 4 samples: every colour finite, the interior pixels
within the accuracy target, the shadow-edge and silhouette pixels within 99.9% of 1 count. And
what two of them are for: acne shows without bias and goes with the default's."""

import numpy as np
import pytest

from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, compare_shadows
from dodgeshade.accuracy.hardcases import shadow_cases
from dodgeshade.accuracy.study import GL
from dodgeshade.reference.render import ReferenceRenderer

CASES = {case.name: case for case in shadow_cases()}


@pytest.fixture(scope="module")
def gl():
    return GL("osmesa")


@pytest.mark.parametrize("name", list(CASES))
def test_shadow_hard_case(name, gl):
    frame, resources = CASES[name].build("exact")
    assert frame.shadows is not None and any(d.casts_shadow for d in frame.draws)
    for samples in (1, 4):
        ref = ReferenceRenderer(resources, samples, shadows="imitate").render(frame)
        exact = ReferenceRenderer(resources, samples, shadows="exact").render(frame)
        assert np.isfinite(ref.exact).all() and np.isfinite(exact.exact).all()
        assert (ref.visible[..., 0] >= 0).sum() >= 1000, "the case draws too little to judge"
        c = compare_shadows(gl.image(frame, resources, samples), ref.color, ref.edges, ref.shadow_edges)
        where = f"{name}, {samples} sample(s)"
        assert c.interior.meets_target, (where, c.interior)
        for side in (c.shadow_edge, c.silhouette):
            assert side.pixels == 0 or 1.0 - side.over_1 >= TARGET_WITHIN_1, (where, side)


def test_every_shadow_case_has_a_shadow_except_the_one_texel_map():
    for name, case in CASES.items():
        frame, resources = case.build("exact")
        exact = ReferenceRenderer(resources, shadows="exact").render(frame)
        assert (exact.lit < 1.0).any(axis=-1).sum() >= 30, name
        imitated = ReferenceRenderer(resources, shadows="imitate").render(frame)
        # One texel holds the floor's own depth, which the bias clears: nothing is shadowed.
        assert ((imitated.lit < 1.0).any() is np.False_) == ("map_size 1" in name), name


def acne(name: str) -> tuple[float, float]:
    """On the pixels that exact rays light (off shadow edges): the fraction the imitated maps
    shadow at all, and the largest colour error that costs, in counts."""
    frame, resources = CASES[name].build("exact")
    exact = ReferenceRenderer(resources, shadows="exact").render(frame)
    imitated = ReferenceRenderer(resources, shadows="imitate").render(frame)
    lit = (exact.lit[..., 0] == 1.0) & (exact.visible[..., 0] >= 0) & ~exact.shadow_edges
    error = np.abs(imitated.exact - exact.exact).max(axis=-1)[lit] * 255.0
    return float((imitated.lit[..., 0][lit] < 1.0).mean()), float(error.max())


def test_grazing_sun_acne_shows_without_bias_and_fades_below_two_counts_with_the_default():
    # Measured: no bias, 49% of the lit pixels self-shadowed, up to 46 counts; the default bias
    # (0.02 + 3 texels x tan, tan capped at 16) still dims 15% of them, by at most 1.3 counts,
    # since N.L is 0.03 there.
    share, worst = acne("shadows: sun 1.5 degrees, filter none, no bias")
    assert share > 0.3 and worst > 10.0
    share, worst = acne("shadows: sun 1.5 degrees above the floor")
    assert worst < 2.0
