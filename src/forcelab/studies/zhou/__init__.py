"""Paper B, Zhou, Dong & Li: torque-sensorless non-fragile H∞ control of harmonic-drive arms."""
