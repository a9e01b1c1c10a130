"""Analyses built on the physics core (gait maps)."""

from milligym.analysis.gait_map import Excitation, GaitMap, gait_map

__all__ = ["Excitation", "GaitMap", "gait_map"]
