"""The status response is the aggregator's Snapshot: one field list, read by pydantic from the dataclass."""

from __future__ import annotations

import dataclasses

from pogrl.services.config.settings import RunConfig
from pogrl.services.roles.api.aggregator import Snapshot, StatusAggregator
from pogrl.services.roles.api.schemas import StatusResponse
from tests.services.roles.api.synthetic import feed_synthetic_run


def test_the_response_has_exactly_the_snapshots_fields() -> None:
    assert list(StatusResponse.model_fields) == [f.name for f in dataclasses.fields(Snapshot)]
    schema = StatusResponse.model_json_schema(mode="serialization")
    assert set(schema["properties"]) == {f.name for f in dataclasses.fields(Snapshot)}
    assert schema["properties"]["phase"]["enum"] == ["unknown", "waiting", "training", "done"]


def test_a_snapshot_goes_out_as_it_is(config: RunConfig) -> None:

    aggregator = StatusAggregator(config, timeline_interval_s=0.0)
    feed_synthetic_run(aggregator)
    snapshot = aggregator.snapshot()
    response = StatusResponse.model_validate(dataclasses.asdict(snapshot))
    assert response.model_dump() == dataclasses.asdict(snapshot)
    assert response.return_last40_by_view.full == snapshot.return_last40_by_view["full"]
    assert [a.id for a in response.actors] == ["actor-0", "actor-1"]
    assert response.messages == snapshot.messages != {}
