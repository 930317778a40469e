"""Training progress, fed by MixingState and SampleReport: a bar, or (without one) a line per iteration."""

from __future__ import annotations

import sys

from tqdm import tqdm

from pogrl.proto import MixingState, SampleReport


class Progress:
    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = tqdm(total=total, unit="samples", disable=not enabled, dynamic_ncols=True, smoothing=0.1)
        self.enabled = enabled
        self._n = 0
        self._total = total
        self._iteration = 0
        self._noted: set[str] = set()

    def note(self, message: str) -> None:
        """Say once, on stderr, what the run is doing or waiting for (start-up takes a while)."""
        if message not in self._noted:
            self._noted.add(message)
            tqdm.write(message, file=sys.stderr)

    def update(self, mixing: MixingState | None, report: SampleReport | None) -> None:
        if report is None:
            self.note("waiting for the learner")
            return
        if report.accepted_samples == 0:
            self.note("waiting for the actors' first samples")
        samples = min(report.accepted_samples, self._total)
        self.bar.update(samples - self._n)
        self._n = samples
        ret = "-" if report.return_last40 is None else f"{report.return_last40:.1f}"
        p_partial = "-" if mixing is None else f"{mixing.p_partial:.2f}"
        if self.enabled:
            self.bar.set_postfix({"iter": report.iteration, "return": ret, "p_partial": p_partial}, refresh=False)
        elif report.iteration > self._iteration:
            self._iteration = report.iteration
            print(f"iteration {report.iteration}: {report.accepted_samples}/{self._total} samples, "
                  f"return_last40 {ret}, p_partial {p_partial}", file=sys.stdout, flush=True)

    def close(self) -> None:
        self.bar.close()
