"""The shadow hard cases (dodgeshade.accuracy.hardcases), each drawn by GL at 1 and 4 samples
and judged against exact shadow rays: away from exact shadow edges (more than 2 pixels) GL's
frame is the exact one; the leak cases (a light inside, on and near each bundled closed mesh,
the game with both lights inside the player) meet the accuracy target on their interior pixels
against exact, on OSMesa here and on EGL in a child process, and leak with front faces only.
The reference imitating GL's maps stays the tool that finds which GL step differs: every case
within the target against it too. And what two of them are for: acne shows without bias and
goes with the default's."""

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ROOT

from dodgeshade.accuracy.error_maps import TARGET_WITHIN_1, compare_shadows
from dodgeshade.accuracy.hardcases import leak_cases, shadow_cases
from dodgeshade.accuracy.study import GL, against_exact, shadow_case_judgement
from dodgeshade.frame import shadow_faces
from dodgeshade.reference.render import ReferenceRenderer

CASES = {case.name: case for case in shadow_cases()}
LEAKS = {case.name: case for case in leak_cases()}
ACNE = "shadows: sun 1.5 degrees, filter none, no bias"  # built to show acne: exact rays light what it darkens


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
        image = gl.image(frame, resources, samples)
        c = compare_shadows(image, ref.color, ref.edges, ref.shadow_edges)
        where = f"{name}, {samples} sample(s)"
        assert c.interior.meets_target, (where, c.interior)
        for side in (c.shadow_edge, c.silhouette):
            assert side.pixels == 0 or 1.0 - side.over_1 >= TARGET_WITHIN_1, (where, side)
        away = against_exact(image, exact)["away"]  # measured: at most 1 count in every case
        assert away.pixels > 1000 and (away.max_error <= 1) != (name == ACNE), (where, away)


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


@pytest.mark.parametrize("name", list(LEAKS))
def test_a_light_inside_on_or_near_a_closed_caster_leaks_nothing(name, gl):
    """Against exact shadows, interior pixels within the target at 1 and 4 samples (measured:
    0 counts off on every interior pixel; the game case's 96 x 72 frame too)."""
    [one, four] = shadow_case_judgement(gl, [LEAKS[name]])
    for row in (one, four):
        exact, where = row["exact"], f"{name}, {row['samples']} sample(s)"
        assert exact["interior"]["meets_target"] and exact["interior"]["pixels"] > 2000, (where, exact["interior"])
        assert row["away"]["max_error"] <= 1 and row["imitate"]["interior"]["meets_target"], where
    frame, _ = LEAKS[name].build("exact")
    assert any(not all(d.shadow_front_only) for d in frame.draws if d.casts_shadow), "the rule keeps both faces"


def test_front_faces_only_leak_where_the_rule_keeps_both():
    """The cases catch a leak: with the rule's clearance gone (front faces of every closed part,
    cube faces from POINT_NEAR, as before it), the lights inside and on the casters light what
    exact rays leave dark. (The lights above the player are outside it by more than NEAR_CLOSE
    and need the rule only for its near distance.)"""
    leaking = [n for n in LEAKS if " inside " in n or " on the " in n]
    saved = shadow_faces.CLEARANCE
    shadow_faces.CLEARANCE = -1.0
    try:
        rows = shadow_case_judgement(GL("osmesa"), [LEAKS[n] for n in leaking], samples=(1,))
    finally:
        shadow_faces.CLEARANCE = saved
    for row in rows:
        interior = row["exact"]["interior"]
        assert interior["max_error"] > 50 and interior["over_1"] > 0.01, (row["name"], interior)


def test_the_leak_cases_pass_on_egl():
    """EGL in a child process (the platform is chosen before OpenGL is imported)."""
    code = (
        "import json; from dodgeshade.render.platform import select_platform; select_platform('egl'); "
        "from dodgeshade.accuracy.hardcases import leak_cases; from dodgeshade.accuracy.study import GL, "
        "shadow_case_judgement; print(json.dumps(shadow_case_judgement(GL('egl'), leak_cases())))"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    rows = json.loads(done.stdout.strip().splitlines()[-1])
    assert len(rows) == 2 * len(LEAKS)
    for row in rows:
        assert row["exact"]["interior"]["meets_target"] and row["away"]["max_error"] <= 1, (row["name"], row["samples"])
