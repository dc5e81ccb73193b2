"""GearMesh tools on top of fmpy: run the GearMesh FMU at given loads and speeds, resonance
curves and steady-state responses. Parameter names are the FMU's (SI values)."""

from .config import RPM, default_fmu_path
from .fmu import FMU, GearMeshFMU, ModelError

__all__ = ["FMU", "GearMeshFMU", "ModelError", "default_fmu_path", "RPM"]
