"""Layer 4, figures in one style: diagrams, sections and time series (:mod:`.figures`) and
parameter-plane maps (:mod:`.maps`).  matplotlib only, without pyplot."""

from .figures import (STYLE, label, new_axes, plot_bifurcation, plot_exponents,
                      plot_lyapunov, plot_phase_portrait, plot_poincare, plot_time_series,
                      save)
from .maps import MAP_VARIABLES, plot_map, save_map

__all__ = ["STYLE", "label", "new_axes", "save", "plot_bifurcation", "plot_exponents",
           "plot_poincare", "plot_lyapunov", "plot_time_series", "plot_phase_portrait",
           "plot_map", "save_map", "MAP_VARIABLES"]
