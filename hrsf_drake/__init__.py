"""HRSF-Drake: a body-part-aware human-robot safety framework under ISO/TS 15066, simulated in Drake."""

__version__ = "0.1.0"
