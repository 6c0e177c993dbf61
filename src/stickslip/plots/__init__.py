"""Layer 4, figures in one style: diagrams, sections and time series (:mod:`.figures`) and
parameter-plane maps (:mod:`.maps`).  matplotlib only, without pyplot."""

from .basins import attractor_colours, plot_attractors, plot_basins
from .figures import (FORMATS, PUBLICATION_DPI, STYLE, label, new_axes, parameter_title,
                      plot_bifurcation, plot_exponents, plot_lyapunov, plot_phase_portrait,
                      plot_poincare, plot_time_series, save)
from .maps import MAP_VARIABLES, plot_map, save_map
from .orbits import draw_branch, draw_curves

__all__ = ["STYLE", "FORMATS", "PUBLICATION_DPI", "label", "parameter_title", "new_axes",
           "save", "plot_bifurcation", "plot_exponents", "plot_poincare", "plot_lyapunov",
           "plot_time_series", "plot_phase_portrait",
           "plot_map", "save_map", "MAP_VARIABLES", "plot_basins", "plot_attractors",
           "attractor_colours", "draw_branch", "draw_curves"]
