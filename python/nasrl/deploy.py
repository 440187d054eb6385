"""Policies for the microcontroller (the C++ nasrl::deploy)."""

from ._core.deploy import export_c_header, load_policy, save_policy

__all__ = ["export_c_header", "load_policy", "save_policy"]
