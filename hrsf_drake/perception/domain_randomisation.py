"""Domain randomisation of training frames: what the renderer does not vary, varied at training time.

The renderer (`scene_sampling`) draws flat-coloured clothing, plain boxes as clutter and a uniform
background colour; real cells have textured walls, floors, clothes and machines. So that the
networks learn the person's shape rather than the renderer's flat shading, a training frame may get

- `replace_background`: every pixel outside the person (the robot, the cell and the background
  alike, so the network cannot learn "whatever is not flat is the person") replaced by a
  procedural texture;
- `modulate_person`: the person's pixels multiplied by a smooth texture of gains (printed cloth,
  folds, uneven light), keeping their outline.

The textures (`procedural_texture`) are a pure function of the generator: smooth colour noise at a
random scale, stripes at a random angle and period, or a checkerboard, each with random colours
and a little noise. Plain numpy and OpenCV: no Drake, no torch.
"""

from __future__ import annotations

import cv2
import numpy as np

TEXTURE_KINDS = ("noise", "stripes", "checker")


def procedural_texture(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """An (height, width, 3) uint8 texture of a random kind (see the module docstring)."""
    kind = TEXTURE_KINDS[int(rng.integers(len(TEXTURE_KINDS)))]
    if kind == "noise":
        cells = int(rng.integers(2, 24))
        low = rng.uniform(0, 255, (cells, max(2, int(cells * width / height)), 3))
        texture = cv2.resize(low.astype(np.float32), (width, height),
                             interpolation=cv2.INTER_CUBIC)
    else:
        a, b = rng.uniform(0, 255, 3), rng.uniform(0, 255, 3)
        period = rng.uniform(6, 80)
        y, x = np.mgrid[0:height, 0:width].astype(np.float32)
        angle = rng.uniform(0, np.pi)
        u = (x * np.cos(angle) + y * np.sin(angle)) / period
        if kind == "stripes":
            mix = (np.sin(2 * np.pi * u) > rng.uniform(-0.6, 0.6)).astype(np.float32)
        else:
            v = (-x * np.sin(angle) + y * np.cos(angle)) / period
            mix = ((np.floor(u) + np.floor(v)) % 2).astype(np.float32)
        mix = cv2.GaussianBlur(mix, (0, 0), rng.uniform(0.3, 2.0))
        texture = mix[..., None] * a + (1 - mix[..., None]) * b
    texture = texture + rng.normal(0, rng.uniform(0, 12), texture.shape)
    return np.clip(texture, 0, 255).astype(np.uint8)


def replace_background(rng: np.random.Generator, color: np.ndarray,
                       parts: np.ndarray) -> np.ndarray:
    """`color` with every pixel whose part label is 0 (not the person) taken from a new texture."""
    h, w = parts.shape
    texture = procedural_texture(rng, h, w)
    return np.where((parts == 0)[..., None], texture, color)


def modulate_person(rng: np.random.Generator, color: np.ndarray, parts: np.ndarray) -> np.ndarray:
    """`color` with the person's pixels (part label > 0) multiplied by gains of 0.55 to 1.45 from a
    texture, so that the outline stays and the flat shading goes."""
    h, w = parts.shape
    gains = 0.55 + 0.9 * procedural_texture(rng, h, w).astype(np.float32) / 255.0
    person = (parts > 0)[..., None]
    modulated = np.clip(color.astype(np.float32) * gains, 0, 255).astype(np.uint8)
    return np.where(person, modulated, color)


def randomise(rng: np.random.Generator, color: np.ndarray, parts: np.ndarray, *,
              background_probability: float, person_probability: float) -> np.ndarray:
    """`color` with the background replaced and the person modulated, each with its probability."""
    if rng.random() < background_probability:
        color = replace_background(rng, color, parts)
    if rng.random() < person_probability:
        color = modulate_person(rng, color, parts)
    return color
