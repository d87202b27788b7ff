"""dodgeshade: a deterministic 3D dodge game rendered headless with classic shading."""

__version__ = "0.1.0"
