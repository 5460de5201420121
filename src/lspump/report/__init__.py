"""The report stage: self-contained HTML reports of studies and validations."""

from .study import render, write_report
from .validation import render_validation, write_validation_report

__all__ = ["render", "write_report", "render_validation", "write_validation_report"]
