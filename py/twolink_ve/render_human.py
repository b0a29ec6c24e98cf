"""The ``"human"`` render mode: a pygame window showing the core's frames. Only pygame's
display is initialised: ``pygame.init()`` would also start audio, which on a machine without
sound prints ALSA and XDG errors (even inside Gymnasium's ``check_env``)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled


class Window:
    """A window of ``size`` (width, height) pixels, refreshed at most ``fps`` times a second."""

    def __init__(self, size: tuple[int, int], fps: float) -> None:
        os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
        try:
            import pygame
        except ImportError as e:
            raise DependencyNotInstalled(
                'pygame is not installed: run `pip install "twolink-ve[render]"`'
            ) from e
        self._pg: Any = pygame
        self._size = size
        self._open()
        self._clock = pygame.time.Clock()
        self._fps = fps

    def _open(self) -> None:
        pg = self._pg
        pg.display.init()
        pg.display.set_caption("TwoLinkVE-v0")
        self._screen = pg.display.set_mode(self._size)

    def show(self, frame: np.ndarray) -> None:
        """Draws an RGB frame of shape (height, width, 3)."""
        pg = self._pg
        if not pg.display.get_init():
            # The display is one per process: closing another env's window shut it down.
            self._open()
        pg.event.pump()
        surface = pg.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        """Closes the window."""
        self._pg.display.quit()
