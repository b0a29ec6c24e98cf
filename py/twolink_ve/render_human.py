"""The ``"human"`` render mode: a pygame window showing the frames the core draws."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled


class Window:
    """A window of ``size`` (width, height) pixels, refreshed at most ``fps`` times a second."""

    def __init__(self, size: tuple[int, int], fps: int) -> None:
        try:
            import pygame
        except ImportError as e:
            raise DependencyNotInstalled(
                'pygame is not installed: run `pip install "twolink-ve[render]"`'
            ) from e
        self._pg: Any = pygame
        pygame.init()
        pygame.display.init()
        pygame.display.set_caption("TwoLinkVE-v0")
        self._screen = pygame.display.set_mode(size)
        self._clock = pygame.time.Clock()
        self._fps = fps

    def show(self, frame: np.ndarray) -> None:
        """Draws an RGB frame of shape (height, width, 3)."""
        pg = self._pg
        pg.event.pump()
        surface = pg.surfarray.make_surface(np.transpose(frame, (1, 0, 2)))
        self._screen.blit(surface, (0, 0))
        pg.display.flip()
        self._clock.tick(self._fps)

    def close(self) -> None:
        """Closes the window."""
        self._pg.display.quit()
        self._pg.quit()
