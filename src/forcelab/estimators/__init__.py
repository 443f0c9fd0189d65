"""Estimators: force soft sensors and observers, one module each."""
