"""dodgeshade, a deterministic 3D dodge game rendered headless with classic shading: the
package holds its version (`__version__`) and nothing every stage would have to import."""

__version__ = "0.1.0"
