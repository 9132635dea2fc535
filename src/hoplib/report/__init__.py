"""Reporting: tables (:mod:`hoplib.report.tables`; the SCP iteration table, :mod:`hoplib.report.iterations`)
and figures (:mod:`hoplib.report.figures`)."""
