"""The mirror's hard cases (dodgeshade.accuracy.hardcases.mirror_cases): a grazing view, the floor
reaching the far plane, the mirror with shadows in party mode, each smooth and polished, drawn
by GL at 1 and 4 samples and by the reference with exact reflected rays (and exact shadow
rays): no pixel that is not finite, and GL within target as `dodgeshade error` judges it (the
interior within the accuracy target, the mirror's certain pixels within its mean; its
uncertain pixels apart). And what each case is for: the grazing floor reflects nearly all, the
far plane cuts the floor, party mode sways the reflected walls."""

from dataclasses import replace

import numpy as np
import pytest

from dodgeshade.accuracy.error_maps import compare_to_reference
from dodgeshade.accuracy.hardcases import SMOOTH, _mirror_game, merged_overrides, mirror_cases
from dodgeshade.accuracy.study import GL
from dodgeshade.reference.mirror import schlick
from dodgeshade.reference.render import ReferenceRenderer

CASES = {case.name: case for case in mirror_cases()}


@pytest.fixture(scope="module")
def gl():
    return GL("osmesa")


@pytest.mark.parametrize("name", list(CASES))
def test_mirror_hard_case(name, gl):
    frame, resources = CASES[name].build("exact")
    assert frame.mirror is not None
    for samples in (1, 4):
        ref = ReferenceRenderer(resources, samples, shadows="exact").render(frame)
        assert np.isfinite(ref.exact).all(), "a colour that is not finite reached a pixel"
        image = gl.image(frame, resources, samples)
        c = compare_to_reference(image, ref)
        where = f"{name}, {samples} sample(s)"
        assert c.classes["mirror"].pixels >= 200, (where, "too little mirror to judge")
        assert c.meets_target, (where, c.interior, c.classes["mirror"])
        if "smooth" in name:  # a plane's mirror texture is exact up to rasterisation
            assert c.classes["mirror"].max_error <= 1, (where, c.classes["mirror"])


def _exact(frame, resources):
    return ReferenceRenderer(resources, 1, shadows="exact").render(frame)


def test_the_grazing_floor_is_mostly_what_it_reflects():
    """Fresnel towards 1: the floor (F0 0.3) is nearer the floor that reflects everything than
    its own colour (no mirror) on its far pixels, where Schlick's term is above 0.5."""
    frame, resources = CASES["mirror: grazing view, smooth"].build("exact")
    seen = _exact(frame, resources)
    everything = _exact(replace(frame, mirror=replace(frame.mirror, reflectivity=1.0)), resources).exact
    nothing = _exact(replace(frame, mirror=None), resources).exact  # the floor's own colour
    floor = seen.mirror & ~seen.edges
    closer = np.abs(seen.exact - everything).sum(-1) < np.abs(seen.exact - nothing).sum(-1)
    rows = np.nonzero(floor)[0]
    far = floor & (np.arange(floor.shape[0]) <= rows.min() + (rows.max() - rows.min()) // 4)[:, None]
    # the floor's far quarter, nearest the horizon
    assert floor.sum() > 300 and closer[far].mean() > 0.9 and closer[floor].mean() > 0.25, closer[far].mean()
    assert schlick(0.3, np.array([0.02]))[0] > 0.9  # N.V about 0.02: an eye 0.05 above, 2.5 behind


def test_the_far_plane_cuts_the_floor_and_what_it_reflects():
    """With camera.far 2.5 the floor ends at the far plane (pixels the far plane of 200 shows as
    floor are background), and on the floor both still show, the mirror's image is clipped too:
    its far reflections are the background (the dark sky), not the walls exact rays meet further
    on."""
    frame, resources = CASES["mirror: the floor reaching the far plane, smooth"].build("exact")
    wide, _ = _mirror_game(merged_overrides(SMOOTH, {"camera": {"mode": "first"}}))("exact")
    cut, whole = _exact(frame, resources), _exact(wide, resources)
    assert (whole.mirror & ~cut.mirror).sum() >= 10
    both = cut.mirror & whole.mirror & ~cut.edges & ~whole.edges
    changed = (np.abs(cut.color.astype(int) - whole.color.astype(int)).max(-1) > 2) & both
    assert changed.sum() > 20
    darker = cut.exact.sum(-1) < whole.exact.sum(-1)  # the dark sky mixed in instead of a lit wall
    assert darker[changed].mean() > 0.9


def test_party_mode_sways_the_mirrors_walls():
    frame, resources = CASES["mirror: shadows and party mode, smooth"].build("exact")
    assert frame.shadows is not None and frame.wobble_phase > 0.0
    swaying = [k for k, d in enumerate(frame.draws) if d.wobble > 0.0]
    assert swaying
    draws = tuple(replace(d, wobble=0.0) if k in swaying else d for k, d in enumerate(frame.draws))
    still, swayed = _exact(replace(frame, draws=draws), resources), _exact(frame, resources)
    mirror = swayed.mirror & still.mirror & ~swayed.edges & ~swayed.mirror_edges
    moved = np.abs(swayed.color.astype(int) - still.color.astype(int)).max(-1) > 2
    assert moved[mirror].sum() > 20
