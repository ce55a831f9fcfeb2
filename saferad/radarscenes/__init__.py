"""RadarScenes-format data: the format (:mod:`.format`), the reader (:mod:`.reader`), the
framing into one cloud per cycle (:mod:`.framing`) and the only writer (:mod:`.writer`).

Every problem with a file is raised as a :class:`RadarScenesFormatError` naming the
sequence, the file and the field. See ``research/radarscenes-format.md``.
"""

from saferad.radarscenes.format import (
    FRAME_MODES,
    LABEL_GROUPS,
    ODOMETRY_DTYPE,
    ODOMETRY_FIELDS,
    PIPELINE_FIELDS,
    RADAR_DTYPE,
    RADAR_FIELDS,
    VRU_LABELS,
    Label,
    RadarScenesFormatError,
)
from saferad.radarscenes.framing import Frames, build_frames, frame_of_scans
from saferad.radarscenes.reader import (
    RadarSequence,
    ScanTable,
    ScanView,
    iter_sequences,
    list_sequences,
    read_sequence,
    resolve_data_dir,
)
from saferad.radarscenes.writer import write_sequence

__all__ = [
    "FRAME_MODES", "LABEL_GROUPS", "ODOMETRY_DTYPE", "ODOMETRY_FIELDS", "PIPELINE_FIELDS",
    "RADAR_DTYPE", "RADAR_FIELDS", "VRU_LABELS", "Frames", "Label", "RadarScenesFormatError",
    "RadarSequence", "ScanTable", "ScanView", "build_frames", "frame_of_scans",
    "iter_sequences", "list_sequences", "read_sequence", "resolve_data_dir", "write_sequence",
]
