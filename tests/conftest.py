import os
import re
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from dodgeshade.render.platform import select_platform

# No wall clock in property tests either: Hypothesis's default 200 ms deadline per example and
# its too_slow health check fail a test when a loaded machine is slow, not when the code is wrong.
settings.register_profile("dodgeshade", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("dodgeshade")

# GL tests in this process render on OSMesa (PyOpenGL fixes its platform once per process);
# EGL is exercised in child processes.
select_platform("osmesa")

from dodgeshade.config import parse_config  # noqa: E402
from dodgeshade.sim.game import Game  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ROOT / "configs"


def make_config(map_text: str, extra: str = "", path: str = "test.toml"):
    """A scene config from a map and extra TOML, checked by the real loader."""
    text = f"[arena]\nmap = '''\n{textwrap.dedent(map_text).strip(chr(10))}\n'''\n" + textwrap.dedent(extra)
    return parse_config(text.encode(), path)


def make_game(map_text: str, extra: str = "", seed: int = 1) -> Game:
    return Game(make_config(map_text, extra), seed)


def run_cli(*args, cwd=ROOT, timeout=120, env=None, stdin=None):
    """Run the dodgeshade command line in a separate process (with extra environment `env`)."""
    return subprocess.run(
        [sys.executable, "-m", "dodgeshade", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ, **env) if env else None,
        stdin=stdin,
    )


# A plain progress line on stderr (dodgeshade/progress.py), e.g. "render: 1/120 frames (1%), ...":
# one comes every 5 s of a long command, so a run that fails late on a loaded machine shows some.
PROGRESS_LINE = re.compile(r"^[\w ]+: \d+/\d+ .*\(\d+%\), ")


def assert_clean_error(result, *fragments, code=2):
    """Exit `code`, one paragraph starting "error: " after any progress lines, no traceback,
    naming every fragment."""
    assert result.returncode == code, (result.returncode, result.stdout[-2000:], result.stderr[-2000:])
    assert "Traceback" not in result.stderr, result.stderr
    message = [line for line in result.stderr.strip().splitlines() if not PROGRESS_LINE.match(line)]
    assert len(message) == 1 and message[0].startswith("error: "), result.stderr
    for fragment in fragments:
        assert fragment in message[0], (fragment, result.stderr)


@pytest.fixture
def configs():
    return CONFIGS


# Markers (registered in pyproject.toml), assigned here and only here, by module, fixture or test
# name, so that test files carry no marker lines. The fast loop is `scripts/dev quick`:
# pytest -m "not slow and not x11" (docs/testing.md).
GL_MODULES = {
    "test_shadow_accuracy",
    "test_shadow_hardcases",
    "test_camera",
    "test_config_search",
    "test_follow_visibility",
    "test_distributed",
    "test_executors",
    "test_goldens",
    "test_play_window",
    "test_pyrender_bridge",
    "test_pytest_plugin",
    "test_reference_analytic",
    "test_reference_cli",
    "test_reference_hardcases",
    "test_mirror_hardcases",
    "test_mirror_classes",
    "test_mirror_imitate",
    "test_mirror_study",
    "test_reference_render",
    "test_reference_resolve",
    "test_docs_run",
    "test_render_run",
    "test_outputs_runs",
    "test_render_shading",
    "test_render_culling",
    "test_shadows_gl",
    "test_wall_grid",
    "test_watching",
}
GL_FIXTURES = {"gl", "gl_sampler", "gl_rows"}
X11_MODULES = {"test_play_window"}
SLOW_MODULES = {
    # the plugin's whole pytest sessions (pytester, 0.3 s a test); its decisions are in the fast
    # loop as functions of their inputs (test_golden_decisions, test_plugin_state)
    "test_golden_plugin",
    "test_c01_one_writer",
    "test_c02_own_files",
    "test_c03_inputs_apart",
    "test_c08_orphans",
    "test_c09_assets",
    "test_dev_script",
    "test_watching",
    "test_wheel",
    "test_config_search",
    "test_diff_cli",
    "test_distributed",
    "test_executors",
    "test_goldens",
    "test_play_window",
    "test_pytest_plugin",
    "test_reference_analytic",
    "test_reference_cli",
    "test_reference_hardcases",
    "test_mirror_hardcases",
    "test_mirror_imitate",
    "test_reference_render",
    "test_render_run",
    "test_outputs_runs",  # renders; the output policy's fast cases are test_output_policy's table
}
SLOW_FIXTURES = {"generated", "reflections_runs"}  # the asset generator; test_mirror_classes' GL and reference runs
# "module::test" of slow tests in otherwise quick modules (child processes, a browser), or
# "module::test[id]" for one parameter of a test whose other parameters stay in the fast loop.
SLOW_TESTS = {
    "test_docs_run::test_every_block_of_a_page_runs",
    "test_mirror_classes::test_a_config_without_a_mirror_writes_no_mask_and_marks_no_surface",
    "test_reflection_bench::test_one_quick_measurement_draws_the_mirror_in_one_scene_only",
    "test_mirror_study::test_a_scaled_mirror_texture_is_sampled_at_the_frames_pixels",
    "test_mirror_study::test_the_steps_reach_the_floors_program",
    # the slowest of the fast loop after the stop-35 merges (0.9 - 2.2 s each), to keep it under 60 s
    "test_cli::test_validate_accepts_the_bundled_configs",
    "test_packaging::test_sample_counts_the_platform_does_not_honour_are_refused[2]",
    "test_shadows_gl::test_each_maps_own_instances_give_the_frames_of_every_instance_in_every_map",
    "test_reflections::test_without_a_reflecting_floor_no_mirror_program_is_compiled_and_no_pass_runs",
    "test_camera::test_gl_and_the_reference_agree_at_and_near_the_vertical[3.5]",
    # the slowest of the fast loop after the stop-34 merges, to keep it under 60 s
    "test_c06_user_faults::test_a_disk_that_fills_during_a_run",
    "test_packaging::test_a_command_that_needs_a_missing_extra_names_it",
    "test_packaging::test_bundled_configs_can_be_named_from_any_folder",
    "test_diff_markdown::test_diff_markdown_writes_the_summary",
    "test_reflections::test_the_polished_floor_is_within_two_counts_of_exact_rays",
    "test_reflections::test_a_reflecting_floor_compiles_the_mirrors_programs_and_draws_the_pass",
    # chrome and glass: the renders of several configs, processes and frames (each over 1.5 s here)
    "test_curved_gl::test_two_processes_draw_chrome_and_glass_to_the_same_bytes",
    "test_curved_gl::test_without_a_curved_surface_no_program_is_compiled_no_pass_runs_no_texture_is_made",
    "test_curved_gl::test_light_trapped_inside_after_max_inside_segments_is_dark",
    "test_curved_gl::test_glass_bends_what_lies_behind_it",
    "test_curved_gl::test_the_mesh_sphere_holds_every_vertex",
    "test_curved_gl::test_shadows_and_party_frames_draw_the_cube_maps[shadows]",
    "test_curved_gl::test_chrome_and_glass_compile_the_curved_programs_for_the_actors_method",
    # The fault classes' slow cases (tests/faults): the fast loop keeps the quick ones of classes
    # 4 to 7 and 10 (7 cases, a few seconds); classes 1 - 3, 8 and 9 (renders, locks, workers) run in the
    # whole suite.
    "test_c04_verified_state::test_a_good_checkpoint_plays_on_to_the_same_hash",
    "test_c04_verified_state::test_any_flipped_bit_is_refused",
    "test_c04_verified_state::test_values_out_of_range_are_refused_even_with_a_valid_checksum",
    "test_c04_verified_state::test_header_faults_are_refused",
    "test_c04_verified_state::test_special_files_as_checkpoints_are_refused",
    "test_c04_verified_state::test_resume_renders_again_every_frame_that_does_not_decode_at_the_run_size",
    "test_c04_verified_state::test_resume_over_damaged_records_and_manifest_is_clean",
    "test_c05_diff::test_nothing_on_either_side_is_bad_input",
    "test_c05_diff::test_an_empty_actual_folder_fails_listing_every_missing_frame",
    "test_c05_diff::test_names_differing_only_in_case_are_an_error_on_either_side",
    "test_c05_diff::test_a_passing_diff_still_passes",
    "test_c06_user_faults::test_fifos_devices_and_oversize_files_as_any_input",
    "test_c06_user_faults::test_a_gates_file_and_a_png_that_are_special_files",
    "test_c06_user_faults::test_deep_nesting_and_bad_bytes_in_every_text_input",
    "test_c06_user_faults::test_wrongly_typed_jobs_values",
    "test_c06_user_faults::test_every_output_option_on_a_read_only_file_system",
    "test_c06_user_faults::test_every_output_option_on_a_full_disk",
    "test_c06_user_faults::test_file_where_a_folder_is_needed_and_missing_folders",
    "test_c06_user_faults::test_nothing_is_created_when_an_argument_is_bad",
    "test_c07_bounded::test_a_texture_over_the_pixel_cap_is_refused_from_its_header",
    "test_c07_bounded::test_input_scripts_are_parsed_in_memory_proportional_to_their_events",
    "test_c10_exit_codes::test_bad_input_is_2_on_every_command_never_1",
    "test_c10_exit_codes::test_an_interrupted_render_exits_130_and_says_so_in_its_manifest",
    "test_c07_bounded::test_E_cells_count_against_the_enemy_limit",
    "test_shadow_reference_cli::test_reference_shadows_in_both_modes_and_the_manifest_says_which",
    "test_shadow_accuracy::test_gl_shadows_meet_the_target_against_the_imitating_reference",
    "test_shadow_accuracy::test_gl_shadows_are_the_exact_ones_away_from_shadow_edges",
    "test_shadow_hardcases::test_the_leak_cases_pass_on_egl",
    "test_shadow_hardcases::test_front_faces_only_leak_where_the_rule_keeps_both",
    "test_rays::test_the_grids_give_the_brute_forces_answer",
    "test_reflections::test_a_smooth_mirror_is_the_exact_one_and_shows_the_scene_upside_down[shadows]",
    "test_reflections::test_the_polished_floor_is_within_two_counts_of_exact_rays[osmesa shadows]",
    "test_reflections::test_the_polished_floor_is_within_two_counts_of_exact_rays[egl]",
    "test_reflections::test_the_polished_floor_is_within_two_counts_of_exact_rays[egl shadows]",
    "test_reflections::test_two_processes_draw_the_mirror_to_the_same_bytes",
    "test_reflections::test_a_grazing_view_reflects_by_fresnel",
    # GL against the exact reference on the chrome and glass (reference frames of 8 - 10 s at 320 x 240)
    "test_curved_accuracy::test_the_bundled_chrome_and_glass_are_within_the_stated_bound_of_exact_rays",
    "test_curved_accuracy::test_the_mip_mapped_cube_keeps_its_error_as_its_faces_grow",
    "test_curved_accuracy::test_a_curved_hard_case_is_within_the_stated_bound",
    "test_curved_accuracy::test_glass_of_index_one_equals_exact_in_eight_bits",
    "test_wall_grid::test_grid_shadows_meet_the_edge_target_against_exact_and_the_maps_do_not",
    "test_assets::test_stone_normals_lean_towards_the_gaps",
    "test_determinism::test_two_processes_give_identical_hash_logs",
    "test_determinism::test_a_different_seed_gives_a_different_log",
    "test_determinism::test_recorded_autopilot_replays_every_hash",
    "test_bench_sections::test_the_interrupt_section_interrupts_every_round_cleanly",
    "test_diff_report::test_the_report_opens_in_chromium_and_shows_the_failing_frame",
    "test_pyrender_bridge::test_egl_platform_attributes_the_bridge_overrides",
    "test_render_culling::test_culled_frames_are_the_naive_frames_byte_for_byte",
    "test_render_culling::test_culling_the_colour_pass_leaves_the_shadow_maps_whole",
    "test_scripts::test_verify_command_exit_codes",
    "test_interrupts::test_a_render_stops_at_the_frame_in_which_ctypes_hid_ctrl_c",
    "test_setup::test_dev_run_times_the_render_from_its_own_start_not_the_bootstraps",
    "test_follow_visibility::test_the_visibility_tool_measures_a_run_from_the_command_line",
    "test_packaging::test_manifest_names_the_final_and_the_last_frames_state_hash",
    "test_packaging::test_sample_counts_the_platform_does_not_honour_are_refused[3]",
    "test_follow_camera::test_a_version_1_checkpoint_is_refused_by_name[render]",
    "test_shadow_hardcases::test_every_shadow_case_has_a_shadow_except_the_one_texel_map",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: enemy under a point light]",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: map_size 2048]",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: point light at a fragment]",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: point light touching a wall]",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: caster touching its receiver, flat]",
    "test_shadow_hardcases::test_shadow_hard_case[shadows: caster touching its receiver, normalmap]",
    # The three pages whose quick blocks take longest (5 - 8 s each): whole suite only.
    "test_docs_run::test_the_quick_blocks_of_a_page_run[accuracy.md]",
    "test_docs_run::test_the_quick_blocks_of_a_page_run[goldens.md]",
    "test_docs_run::test_the_quick_blocks_of_a_page_run[reflections.md]",
    # The fast loop keeps one leak case of each kind: inside, on, and within NEAR_CLOSE of a caster.
    *(
        f"test_shadow_hardcases::test_a_light_inside_on_or_near_a_closed_caster_leaks_nothing[shadows: {case}]"
        for case in (
            "the game, both point lights inside the player",
            "point light inside the player",
            "point light inside the enemy",
            "point light inside the star",
            "point light on the player",
            "point light on the enemy",
            "point light on the star",
            "point light 0.02 above the player",
            "point light 0.03 above the player",
        )
    ),
    # the curved surfaces' whole frames (tests/test_curved_reference.py): the unit tests stay fast
    "test_curved_reference::test_glass_of_index_one_vanishes",
    "test_curved_reference::test_a_chrome_sphere_shows_the_checker_behind_the_camera_where_the_mirrored_ray_meets_it",
    "test_curved_reference::test_thin_glass_mixes_its_own_colour_the_reflection_and_what_lies_behind_by_the_formula",
    "test_curved_reference::test_curved_pixels_are_finite_and_within_range",
    "test_curved_reference::test_total_internal_reflection_keeps_the_light_in_the_glass",
    "test_curved_reference::test_curved_pixels_are_the_same_bits_in_separate_processes",
    "test_curved_reference::test_hard_case_is_finite_and_in_range",
    "test_curved_reference::test_hard_case_clear_glass_vanishes",
    "test_curved_reference::test_hard_case_total_internal_reflection",
    "test_curved_reference::test_hard_case_eye_inside_a_refractor_sees_the_scene_unbent",
    "test_curved_reference::test_hard_case_reflectors_in_a_wall_see_the_wall",
    "test_curved_reference::test_the_reflections_config_draws_chrome_and_glass_in_the_reference",
}


# Run after the parallel phase, alone (scripts/dev test): sessions that play in real time (the
# play window's). Nothing in them asserts a time; run beside the parallel phase they would only
# share its CPUs with their renderers. No test is timed against the wall clock (docs/testing.md).
SERIAL_MODULES = X11_MODULES
SERIAL_TESTS: set[str] = set()


def markers_for(module: str, test: str, fixtures, name: str = "") -> set[str]:
    """The markers a test gets from its module's name, its own name (`test`, and `name` with its
    parameter id) and the fixtures it uses."""
    found = set()
    if module in GL_MODULES or GL_FIXTURES & set(fixtures):
        found.add("gl")
    if module in X11_MODULES:
        found.add("x11")
    named_slow = {f"{module}::{test}", f"{module}::{name}"} & SLOW_TESTS
    if module in SLOW_MODULES or named_slow or SLOW_FIXTURES & set(fixtures):
        found.add("slow")
    if module in SERIAL_MODULES or f"{module}::{test}" in SERIAL_TESTS:
        found.add("serial")
    return found


def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module.__name__.rpartition(".")[2] if item.module else ""
        fixtures = getattr(item, "fixturenames", ())
        for name in sorted(markers_for(module, item.originalname, fixtures, item.name)):
            item.add_marker(name)


@pytest.fixture
def rng(request):
    """A generator of the test's own, seeded from its id: the same data whichever tests run
    before it, so `pytest -k` reproduces a failure."""
    return np.random.default_rng(zlib.crc32(request.node.nodeid.encode()))


def require_system(available: bool, what: str, package: str) -> None:
    """Every test that needs a system dependency calls this: without it the test is skipped,
    except under CI=true, where it fails naming the Debian package (CI must not pass by skipping)."""
    if available:
        return
    message = f"needs {what} (Debian package {package}: apt-get install {package})"
    if os.environ.get("CI", "").lower() == "true":
        pytest.fail(f"{message}; under CI=true a missing system dependency is an error, not a skip", pytrace=False)
    pytest.skip(message)
