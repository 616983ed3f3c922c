"""drake_vsadmit: Huang, Zhu et al. (Robotica 2024), vision-based adaptive LT sliding-mode admittance control,
as tested Drake systems.  See README.md and docs/modelling.md."""

__version__ = "0.1.0"
