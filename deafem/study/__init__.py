"""Study kinds and the runner that turns a TOML study into a run folder."""

from .runner import load_study, run_study, KINDS

__all__ = ["load_study", "run_study", "KINDS"]
