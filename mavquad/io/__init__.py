"""Files: telemetry logs (.tlog), flight logs (CSV), parameter files (.parm), mission files
(QGC WPL 110, .plan) and what they would fly, plots.

Imports firmware_sim (parameter and mission stores) and nothing else of mavquad.
"""
