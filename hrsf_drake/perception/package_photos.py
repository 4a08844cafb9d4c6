"""Real photographs of people that ship inside well-kept Python packages, for the sim-to-real check.

Only photographs whose licence is stated as public domain or CC0 (in the package's own docs):

- `astronaut`: scikit-image's `skimage.data.astronaut()`, Eileen Collins (NASA Great Images
  database; "No known copyright restrictions, released into the public domain"), 512 x 512 colour;
- `camera`: scikit-image's `skimage.data.camera()`, a man with a camera on a tripod ("CC0 by the
  photographer (Lav Varshney)"), 512 x 512 grey;
- `grace_hopper`: matplotlib's sample data `grace_hopper.jpg`, Rear Admiral Grace Hopper (U.S. Navy
  official portrait, public domain as a work of the U.S. federal government), 512 x 600 colour.

Nothing is committed or downloaded: the images are read from the installed packages, and every
result quotes the packages' versions (`sources`). `domain_randomisation` keeps these photographs
out of its training backgrounds.

No Drake.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata

import numpy as np


def as_rgb(image) -> np.ndarray:
    """A package's sample image (grey H x W, or H x W x 3 / 4) as contiguous H x W x 3 RGB uint8."""
    image = np.asarray(image)
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=2)
    return np.ascontiguousarray(image[..., :3], dtype=np.uint8)


@dataclasses.dataclass(frozen=True)
class PackagePhoto:
    name: str
    package: str  # the distribution it ships in
    description: str
    licence: str

    def load(self) -> np.ndarray:
        """The photograph as H x W x 3 RGB uint8."""
        if self.package == "scikit-image":
            import skimage.data  # noqa: PLC0415

            image = getattr(skimage.data, self.name)()
        else:
            import matplotlib.cbook  # noqa: PLC0415
            import matplotlib.image  # noqa: PLC0415

            path = matplotlib.cbook.get_sample_data(f"{self.name}.jpg", asfileobj=False)
            image = matplotlib.image.imread(path)
        return as_rgb(image)

    @property
    def source(self) -> str:
        return f"{self.package} {importlib.metadata.version(self.package)}"


PERSON_PHOTOS = (
    PackagePhoto("astronaut", "scikit-image", "Eileen Collins, NASA portrait", "public domain"),
    PackagePhoto("camera", "scikit-image", "a man with a camera on a tripod, outdoors", "CC0"),
    PackagePhoto("grace_hopper", "matplotlib", "Grace Hopper, U.S. Navy portrait",
                 "public domain"),
)


def sources() -> dict[str, str]:
    """The package and version each photograph came from."""
    return {p.name: p.source for p in PERSON_PHOTOS}
