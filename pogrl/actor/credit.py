"""An actor's side of off-policy credit pacing: how much of its grant it has spent."""

from __future__ import annotations

from collections import deque

from pogrl.proto import ActorCredit, TrajectoryBulk, TrajectoryChunk


class CreditLedger:
    """Spent = what the learner accepted from this actor id + the rows this process stepped that are in
    no chunk the learner has seen (rows not sent yet, chunks in flight).

    Chunks below the credit line's `seen_below` have reached the learner: accepted (then they are in
    `accepted`) or dropped (then they are no data at all). So the count stays exact across a restart
    of this actor (a new incarnation's seqs start above its predecessor's, whose late chunks land in
    `accepted`) and across a learner resumed from an older checkpoint (what it lost is in neither).
    """

    def __init__(self) -> None:
        self._in_flight: deque[tuple[int, int]] = deque()  # (seq, new rows) of sent chunks, in seq order
        self._delivered = 0  # new rows of this process's chunks the learner has seen

    def sent(self, chunk: TrajectoryChunk | TrajectoryBulk) -> None:
        self._in_flight.append((chunk.seq, chunk.n_new))

    def spent(self, credit: ActorCredit, stepped: int) -> int:
        """Samples of this actor id counted against `credit.granted`; `stepped`: rows this process stepped."""
        while self._in_flight and self._in_flight[0][0] < credit.seen_below:
            self._delivered += self._in_flight.popleft()[1]
        return credit.accepted + stepped - self._delivered

    def allows(self, credit: ActorCredit, stepped: int) -> bool:
        """Whether the next step is within the grant."""
        return self.spent(credit, stepped) < credit.granted
