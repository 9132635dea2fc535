"""Reporting: tables (:mod:`hoplib.report.tables`) and figures (:mod:`hoplib.report.figures`)."""
