"""`dodgeshade error GL_DIR REF_DIR`: a GL render folder against a reference folder, frame by
frame, interior and silhouette pixels apart (the silhouette masks come from the reference
run's edges/), with shadows the shadow-edge pixels apart too (its shadow_edges/: where a
light that matters changes or is uncertain, docs/accuracy.md), and each reflective surface's
pixels (its mirror/ and mirror_edges/, reference/surfaces.py) as two classes of their own, its
certain and its uncertain pixels, with heat maps on request.

The interior pixels and each surface's certain pixels decide the verdict (the interior's
target, and the surface's mean): a shadow-edge pixel may flip between lit and shadowed, and a
surface's uncertain pixel see another object, with no fault in either renderer's arithmetic,
so their figures are reported beside the others, never folded into a judged class (which would
fail a run for edge flips) nor left out (which would pass it with its edges unseen)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from dodgeshade.accuracy.error_maps import (
    ClassComparison,
    classes_with_surfaces,
    combine_class_comparisons,
    compare_classes,
    error_map,
    heatmap,
    table,
)
from dodgeshade.diff.folders import open_folder
from dodgeshade.diff.images import decode_png
from dodgeshade.errors import UserError
from dodgeshade.image_files import encode_png
from dodgeshade.outputs.owned import OwnedFolder
from dodgeshade.reference.surfaces import BY_NAME, Surface

# Manifest fields that must agree for the comparison to mean what it says.
JSON_NAME, MARKDOWN_NAME = "error.json", "error.md"  # beside a heat map per frame, in --maps
MATCHING = ("size", "samples", "shading", "config_sha256", "frames", "texture_filter")


@dataclass
class FolderComparison:
    frames: list[tuple[str, ClassComparison]]
    total: ClassComparison
    notes: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)  # reference frames with no GL frame: the run fails

    @property
    def meets_target(self) -> bool:
        return not self.missing and all(c.meets_target for _, c in self.frames)

    @property
    def interior_meets(self) -> bool:
        """Whether every frame's interior pixels meet the accuracy target (no frame missing)."""
        return not self.missing and all(c.interior.meets_target for _, c in self.frames)

    def surface_meets(self, name: str) -> bool:
        """Whether a reflective surface's certain pixels meet its mean in every frame."""
        return all(c.class_meets(name) for _, c in self.frames if name in c.targets)

    def surfaces(self) -> dict[str, dict]:
        """Each judged surface: its classes (certain and uncertain), its target and verdict."""
        return {
            name: {
                "certain": name,
                "uncertain": BY_NAME[name].uncertain_class,
                "target_mean": bound,
                "meets_target": self.surface_meets(name),
            }
            for name, bound in self.total.targets.items()
        }

    def as_dict(self) -> dict:
        return {
            "frames": {name: c.as_dict() for name, c in self.frames},
            "total": self.total.as_dict(),
            "surfaces": self.surfaces(),
            "meets_target": self.meets_target,
            "missing": self.missing,
            "notes": self.notes,
        }

    def markdown(self) -> list[str]:
        return table(self.frames + [("all frames", self.total)])


def _notes(gl_manifest: dict | None, ref_manifest: dict | None) -> list[str]:
    if not gl_manifest or not ref_manifest:
        return ["no manifest on one side: the runs' settings could not be checked against each other"]
    notes = []
    for key in MATCHING:
        if key in gl_manifest and key in ref_manifest and gl_manifest[key] != ref_manifest[key]:
            notes.append(f"{key} differs: GL {gl_manifest[key]!r}, reference {ref_manifest[key]!r}")
    if "fast" in (gl_manifest.get("texture_filter"), ref_manifest.get("texture_filter")):
        notes.append(
            'render.texture_filter is "fast": llvmpipe filters 8-bit textures in fixed point, which the '
            'reference does not imitate; use "exact" for the accuracy target'
        )
    if ref_manifest.get("shadows") == "imitate":
        notes.append(
            "the reference imitates GL's shadow maps (--shadows imitate): it finds which GL step differs but "
            "shares the maps' assumptions; judge the shadows against `dodgeshade reference --shadows exact`"
        )
    if ref_manifest.get("mirror") == "imitate":
        notes.append(
            "the reference imitates GL's mirror pass (--mirror imitate): it finds which GL step differs but shares "
            "the texture's assumptions; judge the mirror against `dodgeshade reference --mirror exact`"
        )
    return notes


def compare_folders(gl_dir: str | Path, ref_dir: str | Path, maps_dir: str | Path | None = None) -> FolderComparison:
    gl = open_folder(Path(gl_dir), "GL")
    ref = open_folder(Path(ref_dir), "reference")
    edges_dir = Path(ref_dir) / "edges"
    if not edges_dir.is_dir():
        raise UserError(
            "has no edges/ folder: it must be the output of `dodgeshade reference`, whose silhouette "
            "masks tell interior from silhouette pixels.",
            path=ref_dir,
        )
    names = [n for n in ref.pngs if n in gl.pngs]
    missing = [n for n in ref.pngs if n not in gl.pngs]
    if not names:
        raise UserError(
            f"has none of the reference's frames ({', '.join(list(ref.pngs)[:3]) or 'none'}); "
            "render the same --frames into it.",
            path=gl_dir,
        )
    notes = _notes(gl.manifest, ref.manifest)
    surfaces = reference_surfaces(Path(ref_dir), ref.manifest, notes)
    targets = {s.name: s.target_mean for s in surfaces}
    maps = None
    if maps_dir is not None:
        maps = OwnedFolder(
            maps_dir, "dodgeshade error --maps", [f"{n}.png" for n in names] + [JSON_NAME, MARKDOWN_NAME], "--maps"
        )
        maps.check()  # before the first map is drawn
        maps.open()
    shadow_dir = Path(ref_dir) / "shadow_edges"
    shadowed = shadow_dir.is_dir()
    rows = []
    for name in names:
        a, b = decode_png(gl.pngs[name])[..., :3], decode_png(ref.pngs[name])[..., :3]
        edges = _mask(edges_dir, name, "silhouette")
        if a.shape != b.shape or edges.shape != a.shape[:2]:
            raise UserError(
                f"{name}: GL frame is {a.shape[1]} x {a.shape[0]}, reference {b.shape[1]} x {b.shape[0]}; "
                "render both at the same --size.",
                path=gl.pngs[name],
            )
        shadow_edges = _sized_mask(shadow_dir, name, "shadow-edge", edges.shape) if shadowed else None
        marked = [
            (s.name, s.uncertain_class, *(_sized_mask(Path(ref_dir) / f, name, f, edges.shape) for f in s.folders))
            for s in surfaces
        ]
        rows.append((name, compare_classes(a, b, classes_with_surfaces(edges, shadow_edges, marked), targets)))
        if maps is not None:
            maps.write(f"{name}.png", encode_png(heatmap(error_map(a, b), edges)))
    total = combine_class_comparisons([c for _, c in rows])
    result = FolderComparison(rows, total, notes, missing)
    if maps is not None:
        maps.write(JSON_NAME, json.dumps(result.as_dict(), indent=2) + "\n")
        maps.write(MARKDOWN_NAME, "\n".join(result.markdown()) + "\n")
        maps.finish()
    return result


def reference_surfaces(ref_dir: Path, manifest: dict | None, notes: list[str]) -> list[Surface]:
    """The reflective surfaces whose masks the reference folder holds (its manifest's
    `surfaces`); a folder written before they were marked is read without them, with a note."""
    if manifest is None:
        return []
    if "surfaces" not in manifest:
        notes.append(
            "the reference folder was written before dodgeshade marked reflective pixels (its manifest has no "
            "surfaces): any reflecting floor's pixels count as interior there; run `dodgeshade reference` again "
            "to judge them apart"
        )
        return []
    marked = manifest["surfaces"]
    if not isinstance(marked, dict):
        raise UserError("its surfaces field is not an object; it is not a manifest dodgeshade wrote.", path=ref_dir)
    unknown = [name for name in marked if name not in BY_NAME]
    if unknown:
        raise UserError(
            f"marks the pixels of {unknown[0]!r}, a surface this dodgeshade does not know (it knows "
            f"{', '.join(BY_NAME)}); compare it with the dodgeshade version that wrote it.",
            path=ref_dir / "manifest.json",
        )
    surfaces = [BY_NAME[name] for name in marked]
    for surface in surfaces:
        for folder in surface.folders:
            if not (ref_dir / folder).is_dir():
                raise UserError(
                    f"has no {folder}/ folder, though its manifest says it marks {surface.what}'s pixels; the "
                    "folder is incomplete: run `dodgeshade reference` again with --force.",
                    path=ref_dir,
                )
    return surfaces


def _sized_mask(folder: Path, name: str, what: str, shape):
    mask = _mask(folder, name, what)
    if mask.shape != shape:
        raise UserError(f"{name}: its {what} mask is not the frame's size.", path=folder)
    return mask


def _mask(folder: Path, name: str, what: str):
    path = folder / f"{name}.png"
    if not path.is_file():
        raise UserError(f"has no {what} mask for {name} (expected {path.name}).", path=folder)
    return decode_png(path)[..., 0] > 127
