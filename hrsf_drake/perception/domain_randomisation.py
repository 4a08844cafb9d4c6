"""Domain randomisation of training frames: what the renderer does not vary, varied at training time.

The renderer (`scene_sampling`) draws flat-coloured clothing, plain boxes as clutter and a uniform
background colour; real cells have textured walls, floors, clothes and machines. So that the
networks learn the person's shape rather than the renderer's flat shading, a training frame may get

- `replace_background`: every pixel outside the person (the robot, the cell and the background
  alike, so the network cannot learn "whatever is not flat is the person") replaced by a
  procedural texture;
- `modulate_person`: the person's pixels multiplied by a smooth texture of gains (printed cloth,
  folds, uneven light), keeping their outline;
- `grey`: the colours replaced by their grey level (a monochrome camera, a grey photograph);

and may be seen as a close-up (`closeup_view`): the camera's frames show the whole person at 1 to
6 m, about 100 of 240 pixels tall, while a photograph of a person, or a camera next to the
worker, shows the head and upper body filling the frame. A close-up magnifies the frame so that
the person is 0.9 to 2.2 frame heights tall (at most 4 times: a render enlarged further is only
blur), with the top of the person near the top of the frame.

The textures (`procedural_texture`) are a pure function of the generator: smooth colour noise at a
random scale, stripes at a random angle and period, a checkerboard, each with random colours, or a
random crop of a real photograph (`REAL_PHOTOS`: scikit-image's sample images that show no person,
all CC0 or public domain, as their docstrings in `skimage.data` say), tinted, flipped and scaled;
each with a little noise. The photographs of people in the same packages (`skimage.data.astronaut`,
`camera`, matplotlib's `grace_hopper.jpg`) are kept out: they are the sim-to-real test images.
Plain numpy and OpenCV: no Drake, no torch.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from hrsf_drake.perception.package_photos import as_rgb

TEXTURE_KINDS = ("noise", "stripes", "checker", "photo")
# scikit-image sample images without a person (skimage.data.<name>(); licences in its docstrings:
# brick, grass, gravel CC0 (cc0textures.com); coffee, chelsea CC0; rocket public domain (SpaceX);
# hubble_deep_field public domain (NASA); coins, page, clock, moon: "no copyright restrictions").
REAL_PHOTOS = ("brick", "grass", "gravel", "coffee", "chelsea", "rocket", "hubble_deep_field",
               "coins", "page", "clock", "moon")


@functools.lru_cache(maxsize=1)
def real_photos() -> tuple[np.ndarray, ...]:
    """The `REAL_PHOTOS` as H x W x 3 uint8 arrays (loaded once)."""
    import skimage.data  # noqa: PLC0415 - only training needs it

    return tuple(as_rgb(getattr(skimage.data, name)()) for name in REAL_PHOTOS)


def _photo_texture(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    photos = real_photos()
    photo = photos[int(rng.integers(len(photos)))]
    ph, pw = photo.shape[:2]
    scale = rng.uniform(0.3, 1.0)
    ch = max(8, int(min(ph, pw * height / width) * scale))
    cw = max(8, int(ch * width / height))
    y0, x0 = int(rng.integers(0, ph - ch + 1)), int(rng.integers(0, pw - cw + 1))
    crop = photo[y0:y0 + ch, x0:x0 + cw]
    if rng.random() < 0.5:
        crop = crop[:, ::-1]
    texture = cv2.resize(np.ascontiguousarray(crop), (width, height),
                         interpolation=cv2.INTER_LINEAR).astype(np.float32)
    return texture * rng.uniform(0.6, 1.3, 3) + rng.uniform(-30, 30, 3)


def procedural_texture(rng: np.random.Generator, height: int, width: int) -> np.ndarray:
    """An (height, width, 3) uint8 texture of a random kind (see the module docstring)."""
    kind = TEXTURE_KINDS[int(rng.integers(len(TEXTURE_KINDS)))]
    if kind == "photo":
        texture = _photo_texture(rng, height, width)
    elif kind == "noise":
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


def grey(color: np.ndarray) -> np.ndarray:
    """`color` (H x W x 3 RGB uint8) as its grey level in all three channels."""
    return as_rgb(cv2.cvtColor(color, cv2.COLOR_RGB2GRAY))


def randomise(rng: np.random.Generator, color: np.ndarray, parts: np.ndarray, *,
              background_probability: float, person_probability: float,
              grey_probability: float = 0.0) -> np.ndarray:
    """`color` with the background replaced, the person modulated and the colours made grey, each
    with its probability (no random draw for a probability of 0)."""
    if rng.random() < background_probability:
        color = replace_background(rng, color, parts)
    if rng.random() < person_probability:
        color = modulate_person(rng, color, parts)
    if grey_probability > 0 and rng.random() < grey_probability:
        color = grey(color)
    return color


CLOSEUP_HEIGHT = (0.9, 2.2)  # the person's height after a close-up, in frame heights
CLOSEUP_MAX_SCALE = 4.0
CLOSEUP_TOP = (0.0, 0.2)  # where the top of the person goes, in frame heights from the top


def closeup_view(rng: np.random.Generator, box, shape: tuple[int, int]):
    """A close-up of the person whose box (x0, y0, x1, y1, edges included, as
    `ground_truth.box_from_mask` gives it) is in a frame of `shape` (h, w): (s, (x, y), (x', y')),
    the magnification and a point of the person (the middle of its top edge) with where it goes in
    the frame, or None without a person (box None). The caller builds the affine map
    x' + s (x - x0) (and flips it)."""
    if box is None:
        return None
    h, w = shape
    x0, top, x1, bottom = (float(v) for v in box)
    s = float(np.clip(rng.uniform(*CLOSEUP_HEIGHT) * h / (bottom + 1 - top), 1.0,
                      CLOSEUP_MAX_SCALE))
    target = (rng.uniform(0.3, 0.7) * (w - 1), rng.uniform(*CLOSEUP_TOP) * (h - 1))
    return s, (0.5 * (x0 + x1), top), target
