"""A data-parallel learner group on torch.distributed: N ranks, one model, gradients averaged every step.

Every rank takes its own actors' chunks (pogrl.proto.assignment), keeps its own exactly-once ledger and
reports under its own learner id; the ranks start from rank 0's weights and average their gradients
between backward and the optimiser step, so they hold the same weights after every update. Rank 0
alone publishes weights, writes checkpoints (with every rank's ledger in them) and the summary.

How a run is split among the ranks: pogrl.learner.sharding.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from datetime import timedelta
from typing import Any, Literal

import torch
import torch.distributed as dist

Backend = Literal["gloo", "nccl"]
GROUP_TIMEOUT_S = 600.0  # a rank waits this long in a collective for the others (its batch share filling)
GradHook = Callable[[torch.optim.Optimizer], None]


@dataclass(frozen=True)
class GroupSpec:
    """Where a rank finds its group: rank 0 hosts the TCP store on `host:port` (the launcher picks a free port)."""

    rank: int
    world: int
    port: int
    host: str = "127.0.0.1"
    backend: Backend = "gloo"  # nccl when the learner's tensors live on CUDA

    def __post_init__(self) -> None:
        if not 0 <= self.rank < self.world:
            raise ValueError(f"rank {self.rank} is outside a group of {self.world}")
        if not 0 < self.port < 65536:
            raise ValueError(f"group port {self.port} is not a TCP port")


class LearnerGroup:
    """This process's rank of the group; `join` opens it (blocking until every rank has joined)."""

    def __init__(self, spec: GroupSpec, timeout_s: float = GROUP_TIMEOUT_S) -> None:
        self.spec = spec
        dist.init_process_group(spec.backend, init_method=f"tcp://{spec.host}:{spec.port}", rank=spec.rank,
                                world_size=spec.world, timeout=timedelta(seconds=timeout_s))
        # objects and CPU state travel over gloo whatever the gradients' backend
        self._cpu = dist.new_group(backend="gloo") if spec.backend != "gloo" else dist.group.WORLD

    @property
    def rank(self) -> int:
        return self.spec.rank

    @property
    def world(self) -> int:
        return self.spec.world

    @property
    def lead(self) -> bool:
        return self.spec.rank == 0

    def average_gradients(self, optimizer: torch.optim.Optimizer) -> None:
        """Replace every gradient of `optimizer`'s parameters by its mean over the ranks (one all-reduce)."""
        params = [p for group in optimizer.param_groups for p in group["params"]]
        for p in params:
            if p.grad is None:  # every rank must send the same layout
                p.grad = torch.zeros_like(p)
        flat = torch.cat([p.grad.reshape(-1) for p in params if p.grad is not None])
        dist.all_reduce(flat, op=dist.ReduceOp.SUM, group=self._group_of(flat))
        flat /= self.world
        offset = 0
        for p in params:
            grad = p.grad
            assert grad is not None
            grad.copy_(flat[offset:offset + grad.numel()].view_as(grad))
            offset += grad.numel()

    def broadcast_state(self, algorithm: Any) -> None:
        """Give every rank rank 0's algorithm state (networks, optimiser, counters held as tensors)."""
        state = algorithm.state_dict()
        received = _map_tensors(state, self._broadcast)
        if not self.lead:
            algorithm.load_state_dict(received)

    def exchange(self, payload: dict[str, Any]) -> list[dict[str, Any]]:
        """Every rank's `payload` (plain data and tensors), by rank; no code is unpickled (weights_only)."""
        buffer = io.BytesIO()
        torch.save(payload, buffer)
        data = torch.frombuffer(bytearray(buffer.getvalue()), dtype=torch.uint8)
        sizes = [torch.zeros(1, dtype=torch.int64) for _ in range(self.world)]
        dist.all_gather(sizes, torch.tensor([data.numel()], dtype=torch.int64), group=self._cpu)
        longest = int(max(s.item() for s in sizes))
        padded = torch.zeros(longest, dtype=torch.uint8)
        padded[:data.numel()] = data
        gathered = [torch.zeros(longest, dtype=torch.uint8) for _ in range(self.world)]
        dist.all_gather(gathered, padded, group=self._cpu)
        return [torch.load(io.BytesIO(g[:int(s.item())].numpy().tobytes()), weights_only=True)
                for g, s in zip(gathered, sizes, strict=True)]

    def barrier(self) -> None:
        dist.barrier(group=self._cpu)

    def close(self) -> None:
        if dist.is_initialized():
            dist.destroy_process_group()

    def _group_of(self, tensor: torch.Tensor) -> Any:
        return dist.group.WORLD if tensor.is_cuda or self.spec.backend == "gloo" else self._cpu

    def _broadcast(self, tensor: torch.Tensor) -> torch.Tensor:
        held = tensor.detach()
        wire = held.to(torch.uint8) if held.dtype == torch.bool else held
        wire = wire.clone() if wire.is_cuda else wire.cpu().contiguous().clone()
        dist.broadcast(wire, src=0, group=self._group_of(wire))
        return wire.to(device=held.device, dtype=held.dtype)


def _map_tensors(value: Any, fn: Callable[[torch.Tensor], torch.Tensor]) -> Any:
    """`value` with every tensor leaf replaced by `fn(leaf)`, visited in a fixed order (dicts by insertion)."""
    if isinstance(value, torch.Tensor):
        return fn(value)
    if isinstance(value, dict):
        return {k: _map_tensors(v, fn) for k, v in value.items()}
    if isinstance(value, list | tuple):
        mapped = [_map_tensors(v, fn) for v in value]
        return mapped if isinstance(value, list) else tuple(mapped)
    return value
