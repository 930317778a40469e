"""The issue's question per task: does a guided method beat the same algorithm on the partial view?

"Beats" is the acceptance rule of the results: the guided mean ahead of the partial mean by more
than the two standard errors summed. A guided row is compared with the partial row of its own
algorithm that carries the same override (`-obsnorm` with `-obsnorm`); failing that, the partial
row without one; failing that, the algorithm's only partial row (SAC's `-baseline`). Peers are
left out: they have no guided runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # tables imports this module to append the section
    from pogrl.experiments.report.tables import Row


@dataclass(frozen=True)
class Comparison:
    guided: Row
    partial: Row

    @property
    def difference(self) -> float | None:
        g, p = self.guided.stat.mean, self.partial.stat.mean
        return None if g is None or p is None else g - p

    @property
    def combined_se(self) -> float | None:
        g, p = self.guided.stat.se, self.partial.stat.se
        return None if g is None or p is None else g + p

    @property
    def verdict(self) -> str:
        difference, combined = self.difference, self.combined_se
        if difference is None or combined is None:
            return "too few seeds"
        if difference > combined:
            return "guided ahead"
        if difference < -combined:
            return "partial ahead"
        return "within the summed s.e."


def _partial_for(guided: Row, partials: list[Row]) -> Row | None:
    same = [p for p in partials if p.group.override == guided.group.override]
    if same:
        return same[0]
    plain = [p for p in partials if p.group.override is None]
    if plain:
        return plain[0]
    return partials[0] if len(partials) == 1 else None


def comparisons(table: list[Row]) -> list[Comparison]:
    """One comparison per guided row that has a partial row to stand against, in the table's order."""
    own = [r for r in table if r.group.peer is None]
    out = []
    for guided in (r for r in own if r.group.obs == "guided"):
        partials = [r for r in own if r.group.obs == "partial"
                    and (r.group.task, r.group.algo) == (guided.group.task, guided.group.algo)]
        partial = _partial_for(guided, partials)
        if partial is not None:
            out.append(Comparison(guided, partial))
    return out


def _signed(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def markdown_section(table: list[Row]) -> list[str]:
    """The comparison as Markdown lines; empty when the experiment has no guided row to compare."""
    found = comparisons(table)
    if not found:
        return []
    lines = [
        "",
        "## Guided against partial",
        "",
        "Guided mean minus the same algorithm's partial mean, against the two standard errors summed "
        "(guided ahead when the difference is larger).",
        "",
        "| task | guided | partial | seeds | difference | summed s.e. | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in found:
        combined = "-" if c.combined_se is None else f"{c.combined_se:.2f}"
        lines.append(f"| {c.guided.group.task} | {c.guided.label} | {c.partial.label} | "
                     f"{c.guided.stat.n} / {c.partial.stat.n} | {_signed(c.difference)} | {combined} | {c.verdict} |")
    return lines
