"""The training progress bar, fed by MixingState and SampleReport."""

from __future__ import annotations

from tqdm import tqdm

from pogrl.proto import MixingState, SampleReport


class Progress:
    def __init__(self, total: int, enabled: bool) -> None:
        self.bar = tqdm(total=total, unit="samples", disable=not enabled, dynamic_ncols=True, smoothing=0.1)
        self._n = 0
        self._total = total

    def update(self, mixing: MixingState | None, report: SampleReport | None) -> None:
        if report is not None:
            samples = min(report.accepted_samples, self._total)
            self.bar.update(samples - self._n)
            self._n = samples
            ret = "-" if report.return_last40 is None else f"{report.return_last40:.1f}"
            postfix = {"iter": report.iteration, "return": ret}
            if mixing is not None:
                postfix["p_partial"] = f"{mixing.p_partial:.2f}"
            self.bar.set_postfix(postfix, refresh=False)

    def close(self) -> None:
        self.bar.close()
