"""Linear and nonlinear structure of the clamped-free beam: cantilever modes, Galerkin basis and matrices, third-order terms."""
