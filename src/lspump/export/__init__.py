"""The export stage: the model as an FMI model-exchange FMU (FMI 2.0 and 3.0) built from its
CasADi-generated C code and a small FMI wrapper in C, for Simulink, Amesim, OpenModelica,
Dymola and fmpy (docs/fmu.md)."""

from .fmu import FMI_VERSIONS, FmuExport, build_fmu

__all__ = ["build_fmu", "FmuExport", "FMI_VERSIONS"]
