"""Video writer: frames to an H.264 (yuv420p) MP4 through imageio's ffmpeg plugin, as made."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np

ENCODER_PRESET = "veryfast"
"""x264 speed/size trade-off: encoding must stay a small share of a run's wall time."""


class VideoWriter:
    """Append (height, width, 3) uint8 frames to ``path``; frames are never held in memory.

    The file is finalised by :meth:`close` (also on leaving a ``with`` block, whatever ended
    it), so an interrupted run still leaves a playable video of the frames written.
    """

    def __init__(self, path: str | Path, fps: float, quality: int = 23):
        self.path = Path(path)
        self.frames = 0
        self._writer = imageio.get_writer(
            str(self.path),
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            quality=None,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=[
                "-crf",
                str(int(quality)),
                "-preset",
                ENCODER_PRESET,
                "-movflags",
                "+faststart",
            ],
        )

    def append(self, frame: np.ndarray) -> None:
        """Encode one frame of shape (height, width, 3), dtype uint8, both sizes even."""
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> None:
        """Finish the file (idempotent)."""
        if self._writer is not None:
            self._writer.close()
            self._writer = None

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
