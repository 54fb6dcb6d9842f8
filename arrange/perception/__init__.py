"""Perception: detect, classify and locate typed objects from RGB-D frames, and read a final state.

Uses only the rendered images and the camera model (`arrange.sim.camera_model`, pure numpy); never the
simulator's ground truth.
"""

from arrange.perception.classify import Calibration, CalibrationError, Classification, load_calibration
from arrange.perception.detect import Detection, Detections, DetectParams, detect
from arrange.perception.locate import PerceptionError, Piece, Pieces, UnknownObject, locate

__all__ = [
    "Calibration", "CalibrationError", "Classification", "DetectParams", "Detection", "Detections",
    "PerceptionError", "Piece", "Pieces", "UnknownObject", "detect", "load_calibration", "locate",
]
