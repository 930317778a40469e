"""Pacing: the credits the scheduler grants each live actor within the learner's limit.

The learner reports `sample_limit`, the accepted count it allows now (off-policy: what its
update-to-data rule allows; on-policy: where its batch in progress is full), and per
actor id what it accepted and the newest chunk it saw. The book keeps, per actor id, a cumulative
grant: the samples that id may have stepped over the run. Its outstanding credit is `granted -
accepted` (rows stepped but not yet accepted count against it, wherever they are), and the book
never lets the sum of outstanding credit exceed the window `sample_limit - accepted_samples`. So
the samples stepped by all actors together never exceed the learner's limit, however many actors
there are (docs/scaling.md has the bound).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pogrl.proto import ActorAccepted, ActorCredit

DEAD_GRACE_S = 1.0  # a vanished actor's unspent credit is reclaimed after this long (its last chunks land first)
STALL_S = 10.0  # a live actor holding credit whose account has not moved this long is left out of the split


@dataclass
class Account:
    """One actor id's credit line."""

    granted: int = 0  # cumulative samples this id may have stepped
    accepted: int = 0  # of them, accepted by the learner (its last report)
    seen_below: int = 0  # 1 + the highest chunk seq of this id the learner has seen
    live: bool = False  # its liveliness token is present
    moved_at: float = 0.0  # when its accepted count or its grant last moved
    gone_at: float | None = None  # when its token went away (None: live, or reclaimed)

    @property
    def outstanding(self) -> int:
        return self.granted - self.accepted


class CreditBook:
    """Pure arithmetic, no bus: feed it reports, membership and the time; read `entries()` to broadcast.

    `quantum` (an actor's environments per step) is the unit of every grant, so that an actor, which
    steps all its environments at once, uses its credit exactly; a grant of less than one quantum
    goes out only when less than that is left and the budget's end is reached or no actor holds
    credit (the actor then steps once, less than a quantum past the limit).

    `slices` (on-policy): with more than one actor splitting, each holds at most `1 / slices` of its
    share of the window at a time and is topped up as its samples land, so a slow actor holds back
    only a slice of a batch while the others step the rest. A lone actor gets its whole share at once.
    """

    def __init__(self, quantum: int, target_samples: int, dead_grace_s: float = DEAD_GRACE_S,
                 stall_s: float = STALL_S, slices: int = 1) -> None:
        if quantum < 1 or slices < 1:
            raise ValueError(f"quantum and slices must be at least 1, got {quantum} and {slices}")
        self.quantum, self.target_samples, self.slices = quantum, target_samples, slices
        self.dead_grace_s, self.stall_s = dead_grace_s, stall_s
        self.accounts: dict[str, Account] = {}
        self.active = False  # a report with a sample limit has arrived: the run is paced by credits
        self.limit = 0  # the learner's last sample_limit
        self.total_accepted = 0  # the learner's last accepted_samples

    @property
    def window(self) -> int:
        """Credit the learner's rule allows beyond what it has accepted."""
        return max(0, self.limit - self.total_accepted)

    @property
    def outstanding(self) -> int:
        return sum(account.outstanding for account in self.accounts.values())

    def _account(self, actor_id: str, now: float) -> Account:
        if actor_id not in self.accounts:
            self.accounts[actor_id] = Account(moved_at=now)
        return self.accounts[actor_id]

    def on_report(self, accepted_samples: int, sample_limit: int | None, actors: Mapping[str, ActorAccepted],
                  now: float) -> bool:
        """Take a learner report; True when what the actors are told changed.

        A report below the last one's counts (in all, or for one actor id) is a learner resumed from an
        older checkpoint: its counts are the truth, and every grant restarts at what that learner
        accepted (the samples the old one accepted since are gone; the actors' own counts drop them
        too, see ActorCredit).
        """
        if sample_limit is None:
            return False
        regressed = accepted_samples < self.total_accepted or any(  # also against a restored state
            entry.accepted < self.accounts[a].accepted for a, entry in actors.items() if a in self.accounts)
        changed = regressed or not self.active
        self.active, self.limit, self.total_accepted = True, sample_limit, accepted_samples
        if regressed:
            nothing = ActorAccepted(accepted=0, seen_below=0)  # ids that learner never saw
            actors = {**{a: nothing for a in self.accounts}, **actors}
            for account in self.accounts.values():
                account.granted = 0
        for actor_id, entry in actors.items():
            account = self._account(actor_id, now)
            if (entry.accepted, entry.seen_below) != (account.accepted, account.seen_below):
                changed = True
                if entry.accepted != account.accepted:
                    account.moved_at = now
                account.accepted, account.seen_below = entry.accepted, entry.seen_below
            account.granted = max(account.granted, account.accepted)
        return changed

    def set_live(self, actor_id: str, alive: bool, now: float) -> None:
        """Membership from the liveliness tokens."""
        account = self._account(actor_id, now)
        if alive and not account.live:
            account.live, account.gone_at, account.moved_at = True, None, now
        elif not alive and account.live:
            account.live, account.gone_at = False, now

    def allocate(self, now: float) -> bool:
        """Reclaim the credit of actors gone for `dead_grace_s`, then top the live ones up; True when a
        grant changed."""
        if not self.active:
            return False
        changed = self._reclaim(now)
        live = {a: acc for a, acc in self.accounts.items() if acc.live}
        free = self.window - self.outstanding
        if free <= 0 or not live:
            return changed
        stalled = {a for a, acc in live.items() if acc.outstanding > 0 and now - acc.moved_at >= self.stall_s}
        splitting = [a for a in live if a not in stalled] or list(live)
        held = sum(live[a].outstanding for a in stalled if a not in splitting)
        q = self.quantum
        parts = len(splitting) * (self.slices if len(splitting) > 1 else 1)
        cap = max(q, q * math.ceil(max(0, self.window - held) / (q * parts)))
        # less than a step left: give it out anyway at the budget's end (the run must reach it), or when
        # no actor holds credit (a window under one step must still let the data reach the next update)
        partial = free < q and (self.limit >= self.target_samples or not any(a.outstanding for a in live.values()))
        for actor_id in sorted(splitting, key=lambda a: (live[a].outstanding, a)):
            account = live[actor_id]
            room = min(cap - account.outstanding, free)
            grant = room if partial else q * (room // q)
            if grant <= 0:
                continue
            account.granted += grant
            account.moved_at = now
            free -= grant
            changed = True
        return changed

    def _reclaim(self, now: float) -> bool:
        changed = False
        for account in self.accounts.values():
            if account.gone_at is not None and now - account.gone_at >= self.dead_grace_s:
                account.gone_at = None
                if account.outstanding:
                    account.granted = account.accepted
                    changed = True
        return changed

    def entries(self) -> dict[str, ActorCredit]:
        """What MixingState.credits carries: every live actor id's line."""
        return {a: ActorCredit(granted=acc.granted, accepted=acc.accepted, seen_below=acc.seen_below)
                for a, acc in sorted(self.accounts.items()) if acc.live}

    def state_dict(self) -> dict[str, Any]:
        """The grants (a restarted scheduler must never grant an id less than it already had) and the
        counts they were measured against."""
        accounts = {a: [acc.granted, acc.accepted, acc.seen_below] for a, acc in sorted(self.accounts.items())}
        return {"total_accepted": self.total_accepted, "accounts": accounts}

    def load_state_dict(self, state: Mapping[str, Any], now: float) -> None:
        """Restore the grants; membership comes back with the tokens, the limit with the next report.
        An id whose token does not come back within `dead_grace_s` has its credit reclaimed."""
        self.active, self.limit = False, 0
        self.total_accepted = int(state["total_accepted"])
        self.accounts = {}
        for actor_id, (granted, accepted, seen_below) in state["accounts"].items():
            self.accounts[str(actor_id)] = Account(granted=int(granted), accepted=int(accepted),
                                                   seen_below=int(seen_below), moved_at=now, gone_at=now)
