"""CNP-B: the constrained neural B-spline planner (Kicki et al., IEEE T-RO 2024), the
thesis's second low level (§2.4, §3.2.1). `bspline` holds the trajectory math."""
