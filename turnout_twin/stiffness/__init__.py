"""Trackbed stiffness: BOEF first estimate, calibration, Kalman tracking (MODELS.md section 5)."""
