"""Paper D, Huang, Li & Yang: adaptive admittance control of an exoskeleton with a human."""
