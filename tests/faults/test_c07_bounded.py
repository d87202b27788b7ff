"""Class 7: bounded memory and time on every input: texture pixels and mip-chain memory are
capped and read from the header first, `E` cells count against the enemy limit, input scripts
are parsed a line at a time."""

from __future__ import annotations

import tracemalloc
import zlib

import numpy as np

from dodgeshade.frame.textures import mip_chain, stored_levels
from dodgeshade.inputs.script import read_script

from .helpers import assert_clean_error, copy_config, run_cli


def huge_png(path, width, height):
    """A valid PNG of width x height black pixels, a few hundred KB (a decompression bomb)."""
    row = b"\0" + b"\0" * (width * 3)
    compressor = zlib.compressobj(9)
    data = b"".join(compressor.compress(row) for _ in range(height)) + compressor.flush()

    def chunk(kind, body):
        return len(body).to_bytes(4, "big") + kind + body + zlib.crc32(kind + body).to_bytes(4, "big")

    header = width.to_bytes(4, "big") + height.to_bytes(4, "big") + bytes([8, 2, 0, 0, 0])
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", data) + chunk(b"IEND", b""))


def textured(folder, texture_name):
    return copy_config(folder, f'\n[materials.wall]\ncolor_map = "{texture_name}"\n')


def test_a_texture_over_the_pixel_cap_is_refused_from_its_header(tmp_path):
    huge_png(tmp_path / "bomb.png", 8192, 8192)
    config = textured(tmp_path, "bomb.png")
    result = run_cli("render", config, "--out", tmp_path / "o", "--frames", "0:1", "--size", "64x48", timeout=60)
    assert_clean_error(result, "bomb.png", "8192 x 8192", "at most 4096")
    huge_png(tmp_path / "wide.png", 4096, 4097)
    assert_clean_error(run_cli("validate", textured(tmp_path / "w", "../wide.png")), "no '..'")
    (tmp_path / "w" / "wide.png").write_bytes((tmp_path / "wide.png").read_bytes())
    config = textured(tmp_path / "w", "wide.png")
    result = run_cli("reference", config, "--out", tmp_path / "o2", "--frames", "0:1", "--size", "24x18", timeout=60)
    assert_clean_error(result, "4096 x 4097")


def test_the_mip_chain_holds_no_float64_copy_of_the_image():
    image = np.random.default_rng(3).integers(0, 256, (1024, 1024, 3), dtype=np.uint8)
    tracemalloc.start()
    levels = stored_levels(image, "exact")
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    stored = sum(level.nbytes for level in levels)
    float64_image = image.size * 8
    # The stored levels, the float64 level below level 0 and strips: less than one float64 copy of the image more
    # (the whole-image float64 build peaked at 84 MB here).
    assert peak < stored + float64_image, (peak, stored)
    assert np.array_equal(levels[1], np.round(mip_chain(image)[1] * 65535).astype(np.uint16))


def test_E_cells_count_against_the_enemy_limit(tmp_path):
    def write(enemy_rows):
        rows = ["#" * 200] + enemy_rows + ["#" + "." * 99 + "P" + "." * 98 + "#", "#" * 200]
        path = tmp_path / "many.toml"
        path.write_text("[arena]\nmap = '''\n" + "\n".join(rows) + "\n'''\n")
        return path

    path = write(["#" + "E" * 198 + "#"] * 3)
    assert_clean_error(run_cli("validate", path, timeout=60), "594 enemies", "594 more 'E' cells", "at most 500")
    path = write(["#" + "E" * 100 + "." * 98 + "#"] * 5)
    assert run_cli("validate", path, timeout=60).returncode == 0  # exactly 500


def test_input_scripts_are_parsed_in_memory_proportional_to_their_events(tmp_path):
    config = copy_config(tmp_path)
    small = tmp_path / "small.inputs"
    assert run_cli("simulate", config, "--ticks", "100", "--record", small).returncode == 0
    header, _, _ = small.read_text().partition("---\n")
    comments = "".join(f"# padding line {i:08d} that the parser must skip without keeping it\n" for i in range(200_000))
    big = tmp_path / "big.inputs"
    big.write_text(header + "---\n" + comments)
    size = big.stat().st_size
    tracemalloc.start()
    script = read_script(big)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert script.ticks == 100
    assert peak < size / 4, (peak, size)  # streaming: never the whole file, let alone its lines
