"""RockSample boards: grid size, start cell and rock cells, validated, and the canonical ones."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

Cell = tuple[int, int]  # (x, y); x grows east, y grows north


class RockSampleLayout(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    size: int = Field(ge=1)  # the grid is size x size
    start: Cell
    rocks: tuple[Cell, ...] = Field(min_length=1)

    @model_validator(mode="after")
    def _on_grid(self) -> RockSampleLayout:
        for name, cells in (("start", (self.start,)), ("rocks", self.rocks)):
            for x, y in cells:
                if not (0 <= x < self.size and 0 <= y < self.size):
                    raise ValueError(f"{name} cell {(x, y)} is off the {self.size}x{self.size} grid")
        if len(set(self.rocks)) != len(self.rocks):
            raise ValueError("two rocks share a cell")
        return self

    @property
    def num_rocks(self) -> int:
        return len(self.rocks)


# RS(4,4), RS(5,7): Trey Smith's zmdp generators; RS(7,8): the board this project specifies.
CANONICAL: dict[tuple[int, int], RockSampleLayout] = {
    (4, 4): RockSampleLayout(size=4, start=(0, 2), rocks=((3, 1), (2, 1), (1, 3), (1, 0))),
    (5, 7): RockSampleLayout(size=5, start=(0, 2), rocks=((1, 0), (2, 1), (1, 2), (2, 2), (4, 2), (0, 3), (3, 4))),
    (7, 8): RockSampleLayout(
        size=7, start=(0, 3), rocks=((2, 0), (0, 1), (3, 1), (6, 3), (2, 4), (3, 4), (5, 5), (1, 6))
    ),
}
