"""Perception: detect, classify and locate typed objects from RGB-D frames, and read a final state.

Uses only the rendered images and the camera model (`arrange.sim.camera_model`, pure numpy); never the
simulator's ground truth, and never imports PyBullet.

    frame = render(world, overhead_camera())                        # arrange.sim.camera
    pieces = locate(detect(frame, DetectParams(classes=tuple(spec.kinds))), frame.spec)
    job = problem_from_pieces(spec, pieces)                         # PerceptionError if it cannot plan
    read_board(pieces).placement                                    # FEN placement (chess)
    read_slots(pieces, spec.slots).contents                         # slot name -> class (packing)

The classifier's references live in `calibration.json`; rebuild them with
`python -m arrange.perception.calibrate` after changing the assets or the camera.
"""

from arrange.perception.classify import Calibration, CalibrationError, Classification, load_calibration
from arrange.perception.detect import Detection, Detections, DetectParams, detect
from arrange.perception.locate import PerceptionError, Piece, Pieces, UnknownObject, locate
from arrange.perception.state import (
    BoardGeometry,
    BoardReading,
    PerceivedProblem,
    SlotReading,
    problem_from_pieces,
    read_board,
    read_slots,
)

__all__ = [
    "BoardGeometry", "BoardReading", "Calibration", "CalibrationError", "Classification", "DetectParams",
    "Detection", "Detections", "PerceivedProblem", "PerceptionError", "Piece", "Pieces", "SlotReading",
    "UnknownObject", "detect", "load_calibration", "locate", "problem_from_pieces", "read_board", "read_slots",
]
