"""Contract tests: schemathesis generates requests from the app's OpenAPI schema (in-process ASGI) and
checks every response against it (status codes, content types, bodies, no server errors)."""

from __future__ import annotations

from typing import Any

import pytest
from hypothesis import HealthCheck, settings

from pogrl.services.config.settings import build_config
from pogrl.services.roles.api.app import build_context, create_app
from pogrl.services.roles.api.settings import ApiSettings
from tests.services.roles.api.synthetic import feed_synthetic_run

from .conftest import TOKEN

schemathesis = pytest.importorskip("schemathesis", reason="schemathesis is a dev dependency")


def _app() -> Any:

    config = build_config({"run_id": "run", "steps": 8192, "n_mix": 4096})
    context = build_context(config, lambda key, payload: None, settings=ApiSettings(timeline_interval_s=0.0),
                            token=TOKEN)
    feed_synthetic_run(context.aggregator)
    return create_app(context)


schema = schemathesis.openapi.from_asgi("/openapi.json", _app())


@schema.parametrize()
@settings(max_examples=10, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
def test_api_conforms_to_its_schema_anonymous(case: Any) -> None:
    case.call_and_validate()


@schema.include(path="/api/v1/control").parametrize()
@settings(max_examples=20, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
def test_control_conforms_to_its_schema_with_the_token(case: Any) -> None:
    # The real token replaces whatever Authorization header a generated negative case carries, which
    # can turn that case valid, so the "negative data is rejected" check does not apply here (it
    # runs in the anonymous test); every other check does.
    case.call_and_validate(headers={"Authorization": f"Bearer {TOKEN}"},
                           excluded_checks=[schemathesis.checks.negative_data_rejection])
