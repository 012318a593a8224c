"""SSP 1.0 archives: a bound system written as SystemStructure.ssd + .ssv + FMUs, and any such archive read back as a system."""

from .read import SspArchive, SspError, read_ssp
from .write import write_ssp

__all__ = ["SspArchive", "SspError", "read_ssp", "write_ssp"]
