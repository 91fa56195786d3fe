"""The texels of an image stack as fitting problems built a block at a time, so memory follows the block.

``stack_problems`` over whole images holds every texel's geometry at once:
ωi and ωo are 2 × 3 float64 per texel and light, 4.8 GB each for a
4096 × 4096 stack under 12 lights.  ``StackTexels`` holds only the open
image files; ``take(slice(b, e))`` reads the rows that texels [b, e) lie in
(``StackImages.rows``), builds their problems and drops the rest, which is
what ``brdffit.fit_in_blocks`` asks of its problems.  ``digest()`` names
the data a checkpoint belongs to: a SHA-256 of the stack file and of every
image file, read in pieces.
"""

from __future__ import annotations

import hashlib

from ..batch import Problems
from ._stack import Stack, StackImages, stack_problems

_HASH_PIECE = 1 << 22


class StackTexels:
    """Every texel of ``stack`` (row-major), as ``Problems`` made on demand; a context manager.

    ``len()`` is H·W; ``take(slice)`` gives the problems of a contiguous run of
    texels, equal to the same slice of ``stack_problems(stack, read_stack(stack)[0])``.
    """

    def __init__(self, stack: Stack, loss: str | None = None):
        self.stack = stack
        self._loss = loss
        self.images = StackImages(stack)
        self.height, self.width, self.channels = self.images.height, self.images.width, self.images.channels
        try:
            # the first texel's problem resolves the loss and checks the horizons, the same at every texel
            self.loss = self.take(slice(0, 1)).loss
        except BaseException:
            self.close()
            raise

    def __len__(self) -> int:
        return self.height * self.width

    def take(self, index: slice) -> Problems:
        """The problems of texels ``index`` (a slice with step 1), read from the rows they lie in."""
        if not isinstance(index, slice):
            raise TypeError("StackTexels.take takes a slice of texels")
        begin, end, step = index.indices(len(self))
        if step != 1 or end <= begin:
            raise ValueError(f"texels {index}: give a non-empty slice with step 1")
        first_row, last_row = begin // self.width, (end - 1) // self.width + 1
        pixels = self.images.rows(first_row, last_row)
        problems = stack_problems(self.stack, pixels, self._loss, first_row=first_row, height=self.height)
        offset = first_row * self.width
        return problems.take(slice(begin - offset, end - offset))

    def digest(self) -> str:
        """SHA-256 of the stack file and each image file (the data a checkpoint of these texels belongs to)."""
        digest = hashlib.sha256()
        for path in (self.stack.path, *self.stack.files):
            digest.update(f"{path.name}\0".encode())
            with open(path, "rb") as stream:
                while piece := stream.read(_HASH_PIECE):
                    digest.update(piece)
        return digest.hexdigest()

    def close(self) -> None:
        self.images.close()

    def __enter__(self) -> StackTexels:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
