"""Compiled kernels (Numba, cached): plain scalar float64 code, no Python objects inside.

layout      the flat parameter row and its derived constants
closed_form slip / stick solutions and their derivatives between events
events      root search that cannot miss a switching event
engine      event-to-event state machine, the map H and its derivative, batch entry
"""
