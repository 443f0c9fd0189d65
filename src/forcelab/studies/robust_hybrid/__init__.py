"""Paper C: robust hybrid motion/force control of a two-link arm."""
