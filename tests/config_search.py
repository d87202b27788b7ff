"""What every config the schema accepts must do (docs/accuracy.md, "Every config the schema accepts"): validate or be
refused with a located error; run a few hundred ticks with the autopilot and some toggles,
every frame valid; GL and the float64 reference agree at 64 x 48 on the interior target,
with nothing NaN or infinite. A shadowed config is drawn twice: with its own [shadows] against
the reference imitating its maps (which finds the GL step that differs), and with fine maps
(JUDGED_SHADOWS) against exact shadow rays, the judge: away from exact shadow edges GL's frame is
the exact one, wherever the drawn lights and casters are (a light inside a wall or the player).

Hypothesis profiles (DODGESHADE_SEARCH): "default" (about a minute, the ordinary test run)
and "deep" (an hour, more ticks, both sample counts, more frames compared);
DODGESHADE_SEARCH_EXAMPLES=N changes a profile's number of examples.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np
from hypothesis import HealthCheck, Phase, settings

from dodgeshade.accuracy.error_maps import beyond, compare_to_reference, metrics
from dodgeshade.accuracy.study import AWAY, GL
from dodgeshade.config import parse_config
from dodgeshade.errors import ConfigError, UserError
from dodgeshade.frame.builder import FrameBuilder
from dodgeshade.frame.scene import instance_capacities, load_resources
from dodgeshade.inputs.autopilot import Autopilot
from dodgeshade.reference.render import ReferenceRenderer
from dodgeshade.reference.surfaces import SURFACES
from dodgeshade.sim.game import Game

WIDTH, HEIGHT = 64, 48
# The [shadows] settings a shadowed config's frames are judged against exact rays with: maps
# whose texels are far smaller than a pixel at 64 x 48 and no filter, so that what differs away
# from the exact edges is a leak, not the drawn settings' own blur, acne or map size. The
# drawn settings are held to the imitating reference.
JUDGED_SHADOWS = {"map_size": 1024, "point_map_size": 1024, "filter": "none", "bias_constant": 0.02, "bias_slope": 3.0}
# a reflective surface's certain pixels are held to their mean only where there are this many: the
# search found a one-cell floor whose 8 certain mirror pixels were 4.9 counts mean off exact rays
# (one of them 25: docs/accuracy.md, "What the search found", not fixed)
MIN_SURFACE_PIXELS = 50
AWAY_MAX = 2  # counts: GL against exact, more than 2 pixels from every exact shadow edge and silhouette


@dataclass(frozen=True)
class Budget:
    ticks: int  # simulated per config
    compared: int  # frames rendered by both renderers, spread over the run
    samples: tuple[int, ...]  # sample counts drawn from


# No explain phase: it reruns a slow failing example dozens of times to say which parts matter.
PHASES = (Phase.explicit, Phase.reuse, Phase.generate, Phase.target, Phase.shrink)
PROFILES = {
    "default": Budget(ticks=240, compared=2, samples=(1,)),
    "deep": Budget(ticks=600, compared=4, samples=(1, 4)),
}
# The default profile draws the same configs every run (a fixed seed, SEARCH_SEED: derandomize's
# draws change with what else the process ran before, so a worker of the whole suite drew other
# configs than the module alone): the ordinary suite, and CI with it, never fails on a config it
# has not drawn before; the deep profile draws new ones.
settings.register_profile(
    "config-default",
    max_examples=100,
    deadline=None,
    phases=PHASES,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "config-deep",
    max_examples=10_000,
    deadline=None,
    phases=PHASES,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
PROFILE = os.environ.get("DODGESHADE_SEARCH", "default")
if PROFILE not in PROFILES:
    raise SystemExit(f"DODGESHADE_SEARCH={PROFILE!r}: expected one of {', '.join(PROFILES)}")
BUDGET = PROFILES[PROFILE]
SEARCH_SETTINGS = settings.get_profile(f"config-{PROFILE}")
SEARCH_SEED = 20261220 if PROFILE == "default" else None
if os.environ.get("DODGESHADE_SEARCH_EXAMPLES"):  # a shorter (or longer) run of a profile
    SEARCH_SETTINGS = settings(SEARCH_SETTINGS, max_examples=int(os.environ["DODGESHADE_SEARCH_EXAMPLES"]))


@dataclass
class Outcome:
    refused: str | None = None  # the located error of a refused config
    frames: int = 0  # frames described and validated
    compared: int = 0  # frames both renderers drew


def is_located(error: UserError, path: str) -> bool:
    """A refusal names a file (an asset's, or the config), and in a config the place in it."""
    if not error.path or not error.detail:
        return False
    if isinstance(error, ConfigError):
        return error.path == path and (bool(error.where) or "TOML" in error.detail)
    return True


def check_config(text: str, path: str, taps: dict[int, int], budget: Budget, samples: int = 1) -> Outcome:
    """Load `text` as the config at `path` and run it through every check; an assertion names
    what failed. `taps` maps a tick to the toggles tapped then."""
    try:
        config = parse_config(text.encode(), path)
        resources = load_resources(config)
    except UserError as error:
        assert is_located(error, path), f"refusal without a place: {error}"
        return Outcome(refused=str(error))
    game = Game(config)
    pilot = Autopilot(game.params, config["game"]["seed"])
    builder = FrameBuilder(config, resources, WIDTH, HEIGHT)
    tpf = config["game"]["ticks_per_frame"]
    count = budget.ticks // tpf + 1
    picked = set(np.linspace(0, count - 1, budget.compared).round().astype(int).tolist())
    capacities = instance_capacities(config, resources)
    shadows = config.shadows if config.shadows.enabled else ()
    reflects = {"mirror": builder.mirror_f0 > 0.0, "curved": builder.curved_method is not None}
    lighting = config["lighting"]["model"]
    gl = GL().renderer(resources, WIDTH, HEIGHT, samples, lighting, capacities, shadows, **reflects)
    reference = ReferenceRenderer(resources, samples)
    judged = None  # with shadows: (builder, GL, exact reference) of the frames with JUDGED_SHADOWS
    if config.shadows.enabled:
        fine = replace(config.shadows, **JUDGED_SHADOWS)
        fine_builder = FrameBuilder(config, resources, WIDTH, HEIGHT)
        fine_builder.shadows = fine
        fine_gl = GL().renderer(
            resources, WIDTH, HEIGHT, samples, config["lighting"]["model"], capacities, fine, **reflects
        )
        judged = fine_builder, fine_gl, ReferenceRenderer(resources, samples, shadows="exact")
    outcome = Outcome()
    try:
        for index in range(count):
            while game.tick < index * tpf:
                held, _ = pilot.keys(game.state)
                game.step(held, taps.get(game.tick, 0))
            frame = builder.describe(game.state, index)
            frame.validate()
            outcome.frames += 1
            if index in picked:
                where = f"frame {index} (tick {game.tick})"
                check_pixels(gl, reference, frame, config["render"]["texture_filter"], where)
                if judged is not None and config["render"]["texture_filter"] == "exact":
                    check_exact_shadows(judged, game.state, index, where)
                outcome.compared += 1
    finally:
        gl.delete()
        if judged is not None:
            judged[1].delete()
    return outcome


def check_exact_shadows(judged, state, index: int, where: str) -> None:
    """The frame with JUDGED_SHADOWS' maps, GL against exact shadow rays: away from every exact
    shadow edge and silhouette (more than study.AWAY pixels), at most AWAY_MAX counts off."""
    builder, gl, exact = judged
    frame = builder.describe(state, index)
    ref = exact.render(frame)
    image = gl.render(frame)[0].copy()
    # a reflective surface's pixels show shadows seen along its rays: judged by their own class
    # (check_pixels), not here
    reflective = np.zeros(ref.edges.shape, bool)
    for s in SURFACES:
        reflective |= getattr(ref, s.name) if getattr(ref, s.name, None) is not None else False
    away = beyond(ref.edges | ref.shadow_edges, AWAY) & ~reflective
    worst = metrics(image, ref.color, away)
    assert worst.max_error <= AWAY_MAX, f"{where}: GL against exact shadows, away from their edges {worst}"


def check_pixels(gl, reference, frame, texture_filter: str, where: str) -> None:
    """Both renderers draw the frame, finite; with the exact texture filter (what accuracy
    runs use) GL meets the interior target. The fast filter is held to no bound: llvmpipe
    filters its 8-bit texels in 8-bit fixed point, and under a light a million times the
    usual (attenuation = [1e-6, 1e-6, 1e-6]) the normal map's error of a count moves the
    terminator by whole pixels (docs/accuracy.md, "Every config the schema accepts")."""
    image = gl.render(frame)[0].copy()
    ref = reference.render(frame)
    assert np.isfinite(ref.exact).all(), f"{where}: the reference holds NaN or infinity"
    if texture_filter == "exact":
        # by class, as `dodgeshade error` judges: shadow edges (against the imitating reference's
        # maps), the mirror's and the chrome and glass's uncertain pixels apart, their certain
        # pixels held to their means (reference/surfaces.py), the interior to the accuracy target
        c = compare_to_reference(image, ref)
        assert c.interior.meets_target, f"{where}: GL against the reference, {c.as_dict()}"
        for name in c.targets:  # a mean over a handful of pixels is one pixel's error (docs/accuracy.md)
            if c.classes[name].pixels >= MIN_SURFACE_PIXELS:
                assert c.class_meets(name), f"{where}: GL against the reference, {name}: {c.as_dict()}"
