"""The stock-pyrender baseline: the same scene drawn as a pyrender user would write it, with
pyrender's own shaders and renderer, one node per object (each wall cell a cube node), poses
moved with `scene.set_pose`, and pyrender's OffscreenRenderer."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from dodgeshade.frame.description import Frame
from dodgeshade.frame.meshes import wall_mesh


def _look_pose(view: np.ndarray) -> np.ndarray:
    return np.linalg.inv(view)


def _light_pose(direction) -> np.ndarray:
    """A pose whose -z axis points along -direction (pyrender lights shine down their -z)."""
    z = np.asarray(direction, dtype=float)
    z = z / np.linalg.norm(z)
    helper = np.array([0.0, 1.0, 0.0]) if abs(z[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2] = x, np.cross(z, x), z
    return pose


PARKED = np.diag([1e-6, 1e-6, 1e-6, 1.0])  # where nodes with no instance this frame wait, out of sight


class StockPyrenderScene:
    def __init__(self, config, resources, first: Frame, capacities: dict[str, int]):
        import pyrender
        import trimesh

        self.pyrender = pyrender
        self.scene = pyrender.Scene(ambient_light=np.asarray(first.ambient), bg_color=(*first.background, 1.0))

        def texture(name):
            return pyrender.Texture(source=resources.textures[name], source_channels="RGB") if name else None

        def material(m, normal=None, color=None):
            return pyrender.MetallicRoughnessMaterial(
                baseColorFactor=(*m.diffuse, 1.0),
                metallicFactor=0.0,
                roughnessFactor=0.6,
                baseColorTexture=texture(color),
                normalTexture=texture(normal),
            )

        def textured(part):
            mesh = trimesh.Trimesh(
                vertices=part.positions, faces=part.indices, vertex_normals=part.normals, process=False
            )
            mesh.visual = trimesh.visual.TextureVisuals(uv=part.uvs)
            return mesh

        # One textured unit cube (its 5 visible faces, as the walls are built), one node per wall cell.
        cube = wall_mesh(SimpleNamespace(wall_cells=((0, 0),))).parts[0]
        wall_normal, wall_color = resources.material_maps["wall"]
        cube_mesh = pyrender.Mesh.from_trimesh(
            textured(cube), material=material(resources.materials["wall"], wall_normal, wall_color)
        )
        for r, c in config.arena.wall_cells:
            pose = np.eye(4)
            pose[:3, 3] = (c, 0.0, r)
            self.scene.add(cube_mesh, pose=pose)
        floor_normal, floor_color = resources.material_maps["floor"]
        floor = textured(resources.meshes["floor"].parts[0])
        self.scene.add(
            pyrender.Mesh.from_trimesh(
                floor, material=material(resources.materials["floor"], floor_normal, floor_color)
            )
        )
        self.nodes = {}  # mesh name -> its nodes, one per possible instance
        first_materials = {draw.mesh: draw.materials[0] for draw in first.draws}
        for name, data in resources.meshes.items():
            if name in ("walls", "floor"):
                continue
            parts = [
                trimesh.Trimesh(vertices=p.positions, faces=p.indices, vertex_normals=p.normals, process=False)
                for p in data.parts
            ]
            base = first_materials.get(name, resources.materials.get("player"))
            mesh = pyrender.Mesh.from_trimesh(parts, material=material(base))
            self.nodes[name] = [self.scene.add(mesh, pose=PARKED) for _ in range(capacities.get(name, 1))]
        self.camera = self.scene.add(
            pyrender.PerspectiveCamera(yfov=self._fov(first), aspectRatio=first.width / first.height),
            pose=_look_pose(first.view),
        )
        self.sun = self.scene.add(
            pyrender.DirectionalLight(color=np.ones(3), intensity=float(np.max(first.directional.color)) * 3),
            pose=_light_pose(first.directional.direction),
        )
        self.lamps = []
        for p in first.points:
            pose = np.eye(4)
            pose[:3, 3] = p.position
            self.lamps.append(self.scene.add(pyrender.PointLight(color=np.ones(3), intensity=3.0), pose=pose))
        self.renderer = pyrender.OffscreenRenderer(first.width, first.height)

    @staticmethod
    def _fov(frame: Frame) -> float:
        return 2.0 * np.arctan(1.0 / frame.projection[1, 1])

    def render(self, frame: Frame) -> np.ndarray:
        placed = {draw.mesh: draw.models for draw in frame.draws}
        for name, nodes in self.nodes.items():
            models = placed.get(name, ())
            for i, node in enumerate(nodes):
                self.scene.set_pose(node, models[i] if i < len(models) else PARKED)
        self.scene.set_pose(self.camera, _look_pose(frame.view))
        self.scene.set_pose(self.sun, _light_pose(frame.directional.direction))
        for node, p in zip(self.lamps, frame.points):
            pose = np.eye(4)
            pose[:3, 3] = p.position
            self.scene.set_pose(node, pose)
        color, _ = self.renderer.render(self.scene)
        return color

    def delete(self) -> None:
        self.renderer.delete()
