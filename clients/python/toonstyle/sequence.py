"""Skeleton sequences as numpy arrays.

A Sequence holds ``points``, a #frames by 17 by 2 float64 array of x, y per
key point in the project's joint order (JOINTS), NaN where a point is
missing; ``confidence``, #frames by 17 in [0, 1] (None = 1 where present);
optionally ``depth``, #frames by 17 toward the viewer; and the labels of
proto/toonstyle/v1/common.proto SkeletonSequence.
"""

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from toonstyle.v1 import common_pb2

JOINTS = (
    "pelvis", "r_hip", "r_knee", "r_ankle", "l_hip", "l_knee", "l_ankle", "spine",
    "thorax", "neck", "head", "l_shoulder", "l_elbow", "l_wrist", "r_shoulder",
    "r_elbow", "r_wrist",
)
NUM_JOINTS = len(JOINTS)

_SPACES = {
    "world": common_pb2.COORDINATE_SPACE_WORLD,
    "image": common_pb2.COORDINATE_SPACE_IMAGE,
    "template": common_pb2.COORDINATE_SPACE_TEMPLATE,
}
_SPACE_NAMES = {v: k for k, v in _SPACES.items()}


@dataclass
class Sequence:
    points: np.ndarray                      # (#frames, 17, 2) float64, NaN = missing
    fps: float = 30.0
    character: str = ""
    motion_class: str = ""
    space: str = "world"                    # "world" (y up), "image" (y down), "template"
    unit: str = ""
    confidence: Optional[np.ndarray] = None  # (#frames, 17) or None
    depth: Optional[np.ndarray] = None       # (#frames, 17) or None
    image_width: int = 0
    image_height: int = 0
    warnings: list = field(default_factory=list)  # from the importer, if any

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64)
        if self.points.ndim != 3 or self.points.shape[1:] != (NUM_JOINTS, 2):
            raise ValueError(f"points must be (#frames, 17, 2), got {self.points.shape}")
        n = self.points.shape[0]
        for name in ("confidence", "depth"):
            value = getattr(self, name)
            if value is None:
                continue
            value = np.asarray(value, dtype=np.float64)
            if value.shape != (n, NUM_JOINTS):
                raise ValueError(f"{name} must be ({n}, 17), got {value.shape}")
            setattr(self, name, value)
        if self.space not in _SPACES:
            raise ValueError(f"space must be one of {sorted(_SPACES)}, got {self.space!r}")

    @property
    def num_frames(self):
        return self.points.shape[0]

    def __len__(self):
        return self.num_frames

    def joint(self, name):
        """The #frames by 2 track of one key point, by name."""
        return self.points[:, JOINTS.index(name), :]

    def to_proto(self):
        msg = common_pb2.SkeletonSequence(
            character=self.character, motion_class=self.motion_class, fps=self.fps,
            space=_SPACES[self.space], unit=self.unit, image_width=self.image_width,
            image_height=self.image_height, num_frames=self.num_frames)
        msg.points.extend(self.points.reshape(-1).tolist())
        if self.confidence is not None:
            msg.confidence.extend(self.confidence.reshape(-1).tolist())
        if self.depth is not None:
            msg.depth.extend(self.depth.reshape(-1).tolist())
        return msg

    @classmethod
    def from_proto(cls, msg, warnings=()):
        n = msg.num_frames
        points = np.array(msg.points, dtype=np.float64)
        if points.size != n * NUM_JOINTS * 2:
            raise ValueError(f"sequence has {points.size} point values for {n} frames "
                             f"(want {n * NUM_JOINTS * 2})")

        def per_joint(values):
            arr = np.array(values, dtype=np.float64)
            return arr.reshape(n, NUM_JOINTS) if arr.size else None

        return cls(points=points.reshape(n, NUM_JOINTS, 2), fps=msg.fps,
                   character=msg.character, motion_class=msg.motion_class,
                   space=_SPACE_NAMES.get(msg.space, "world"), unit=msg.unit,
                   confidence=per_joint(msg.confidence), depth=per_joint(msg.depth),
                   image_width=msg.image_width, image_height=msg.image_height,
                   warnings=list(warnings))
