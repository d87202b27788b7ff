"""Class 9: meshes whose numbers are not finite in float32, or whose texture coordinates are
NaN, are refused with file and line; asset names stay inside the config's folder."""

from __future__ import annotations

from .helpers import ROOT, assert_clean_error, copy_config, run_cli

QUAD = (
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
)


def with_mesh(folder, text, name="bad.obj"):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / name).write_text(text)
    return copy_config(folder, f'\n[player]\nmesh = "{name}"\n')


def test_non_finite_numbers_are_refused_with_file_and_line(tmp_path):
    cases = [
        (QUAD.replace("v 1 0 0", "v 1e39 0 0"), "line 2", "vertex position"),  # overflows float32 to inf
        (QUAD.replace("v 1 1 0", "v nan 1 0"), "line 3", "vertex position"),
        (QUAD.replace("v 0 1 0", "v 0 -inf 0"), "line 4", "vertex position"),
        (QUAD.replace("vt 1 0", "vt nan 0"), "line 6", "texture coordinate"),
        (QUAD.replace("vt 0 1", "vt 0 1e300"), "line 8", "texture coordinate"),
        (QUAD.replace("vn 0 0 1", "vn 0 0 NaN"), "line 9", "normal"),
    ]
    for number, (text, line, what) in enumerate(cases):
        config = with_mesh(tmp_path / f"m{number}", text)
        for command in (("validate", config), ("render", config, "--out", tmp_path / f"o{number}", "--frames", "0:1")):
            assert_clean_error(run_cli(*command), "bad.obj", line, what, "float32")
        assert not (tmp_path / f"o{number}").exists()


def test_a_good_mesh_of_our_own_loads(tmp_path):
    assert run_cli("validate", with_mesh(tmp_path, QUAD)).returncode == 0


def test_asset_names_must_stay_inside_the_config_folder(tmp_path):
    outside = tmp_path / "outside.obj"
    outside.write_text(QUAD)
    inside = tmp_path / "proj" / "meshes"
    inside.mkdir(parents=True)
    (inside / "ok.obj").write_text(QUAD)
    names = ("../outside.obj", str(outside), "meshes/../../outside.obj", "/etc/passwd", "C:\\\\x.obj", "..\\\\x.obj")
    for name in names:
        config = copy_config(tmp_path / "proj", f'\n[player]\nmesh = "{name}"\n', name="scene.toml")
        for command in (("validate", config), ("reference", config, "--out", tmp_path / "r", "--frames", "0:1")):
            assert_clean_error(run_cli(*command), "key player.mesh", "a relative path inside the config's folder")
    config = copy_config(tmp_path / "proj", '\n[player]\nmesh = "meshes/ok.obj"\n', name="scene.toml")
    assert run_cli("validate", config).returncode == 0
    texture = copy_config(tmp_path / "proj", '\n[materials.wall]\ncolor_map = "../../x.png"\n', name="t.toml")
    assert_clean_error(run_cli("validate", texture), "materials.wall.color_map")
    assert (ROOT / "configs" / "tiny.toml").exists()
