"""Paper A, Du & Zhu: soft-sensor hybrid force/position and impedance control."""
