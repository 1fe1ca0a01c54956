"""Sensing: the paper's simulated ray sensor (visible cells by ray casting) and its detector."""

from teamsearch.sensing.raycast import visible_cells
from teamsearch.sensing.sensor import Observation, RaySensor, Sensor, SensorSpec

__all__ = ["Observation", "RaySensor", "Sensor", "SensorSpec", "visible_cells"]
