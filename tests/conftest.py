"""Shared helpers of the Python tests."""

from __future__ import annotations

import os

# The "human" render mode is tested without a display.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

OBS_MODES = ("discrete", "index", "continuous")
ACTION_MODES = ("table8", "table5", "none", "continuous")
