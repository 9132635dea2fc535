"""One mission's solve: its set-up from settings, the chained solves along a t_f grid, the grid
itself and the utopia selection over it."""
