"""Run folders, tables, field files and plots."""

from .run_folder import RunFolder, CsvTable, write_json

__all__ = ["RunFolder", "CsvTable", "write_json"]
