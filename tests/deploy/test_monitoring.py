"""The compose profile `monitoring`: Prometheus scrapes the API's /metrics with its token, Grafana is provisioned
with that Prometheus and deploy/grafana/dashboards/pogrl.json, whose every query names metrics the API exports."""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from fastapi.testclient import TestClient
from prometheus_client.parser import text_string_to_metric_families

from pogrl.services.config.settings import build_config
from pogrl.services.roles.api.app import build_context, create_app
from pogrl.services.roles.api.settings import ApiSettings
from tests.deploy.conftest import DEPLOY
from tests.services.roles.api.synthetic import feed_synthetic_run

GRAFANA = DEPLOY / "grafana"
DASHBOARD = GRAFANA / "dashboards" / "pogrl.json"
MONITORING = {"prometheus", "grafana"}
TOKEN = "monitoring-test-token-0123456789"
# Histogram and counter series beside the family name, by family type (what a scrape of an empty family would add).
SUFFIXES = {"counter": ("_total", "_created"), "histogram": ("_bucket", "_count", "_sum", "_created"),
            "summary": ("_count", "_sum", "_created"), "info": ("_info",), "gauge": ("",)}
PROMQL_WORDS = {"by", "without", "on", "ignoring", "group_left", "group_right", "and", "or", "unless", "bool",
                "offset", "inf", "nan"}


def _scrape(settings: ApiSettings, headers: dict[str, str] | None = None) -> Any:
    """GET /metrics of an API app that has seen a synthetic guided run (so every optional gauge is present)."""
    config = build_config({"run_id": "run", "task": "cartpole", "obs": "guided", "steps": 8192, "n_mix": 4096})
    context = build_context(config, lambda key, payload: None, settings=settings, token=TOKEN)
    feed_synthetic_run(context.aggregator)
    return TestClient(create_app(context)).get("/metrics", headers=headers)


@pytest.fixture(scope="module")
def exported() -> dict[str, set[str]]:
    """Metric family -> the series names the API's registry exposes for it, from a real scrape."""
    response = _scrape(ApiSettings(timeline_interval_s=0.0))
    assert response.status_code == 200
    families: dict[str, set[str]] = {}
    for family in text_string_to_metric_families(response.text):
        names = {sample.name for sample in family.samples}
        names |= {family.name + suffix for suffix in SUFFIXES.get(family.type, ())}
        families[family.name] = names
    return families


def _all_names(exported: dict[str, set[str]]) -> set[str]:
    return set().union(*exported.values())


def promql_metric_names(expr: str) -> set[str]:
    """The metric names a PromQL expression selects: identifiers outside strings, label matchers, ranges and
    grouping clauses that are neither functions nor keywords (Grafana's $variables dropped first)."""
    text = re.sub(r'"(?:[^"\\]|\\.)*"|\'(?:[^\'\\]|\\.)*\'', '""', expr)
    text = re.sub(r"\$\{[^}]*\}|\$\w+", "", text)
    text = re.sub(r"\{[^}]*\}", "", text)
    text = re.sub(r"\[[^\]]*\]", "", text)
    text = re.sub(r"\b(?:by|without|on|ignoring|group_left|group_right)\s*\([^)]*\)", "", text)
    names = set()
    for match in re.finditer(r"(?<![\w.])[A-Za-z_:][\w:]*", text):
        followed_by_call = re.match(r"\s*\(", text[match.end():]) is not None
        if not followed_by_call and match.group(0).lower() not in PROMQL_WORDS:
            names.add(match.group(0))
    return names


def _queries(dashboard: dict[str, Any]) -> list[tuple[str, str]]:
    """(panel title, expression) of every query target."""
    return [(panel["title"], target["expr"]) for panel in dashboard["panels"] for target in panel.get("targets", [])]


def unknown_metrics(dashboard: dict[str, Any], exported: set[str]) -> list[str]:
    """'panel: name' for each metric a query names that the API does not export."""
    return [f"{title}: {name}" for title, expr in _queries(dashboard)
            for name in sorted(promql_metric_names(expr) - exported)]


def _dashboard() -> dict[str, Any]:
    data: dict[str, Any] = json.loads(DASHBOARD.read_text())
    return data


def _provisioning(kind: str) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load((GRAFANA / "provisioning" / kind / "pogrl.yaml").read_text())
    return data


@pytest.mark.parametrize(("expr", "names"), [
    ("pogrl_samples_total / pogrl_target_samples", {"pogrl_samples_total", "pogrl_target_samples"}),
    ('sum by (reason) (rate(pogrl_rejected_total{reason!="stale weights"}[$__rate_interval]))',
     {"pogrl_rejected_total"}),
    ("histogram_quantile(0.9, sum by (le, channel) (rate(pogrl_message_size_bytes_bucket[${__rate_interval}])))",
     {"pogrl_message_size_bytes_bucket"}),
    ("pogrl_phase == 1 and on (job) pogrl_paused offset 5m > 1e3", {"pogrl_phase", "pogrl_paused"}),
    ("increase(pogrl_actor_restarts_total[1h:5m])", {"pogrl_actor_restarts_total"}),
])
def test_promql_metric_names_known_answers(expr: str, names: set[str]) -> None:
    assert promql_metric_names(expr) == names


def test_every_dashboard_query_names_only_metrics_the_api_exports(exported: dict[str, set[str]]) -> None:
    assert _queries(_dashboard())
    assert unknown_metrics(_dashboard(), _all_names(exported)) == []


def test_the_check_fails_on_a_metric_the_api_does_not_export(exported: dict[str, set[str]]) -> None:
    """A self-check: an unknown name, and a counter named without its _total, are both reported."""
    dashboard = copy.deepcopy(_dashboard())
    dashboard["panels"][0]["targets"].append({"refId": "Z", "expr": "rate(pogrl_no_such_metric_total[5m])"})
    dashboard["panels"][1]["targets"].append({"refId": "Z", "expr": "pogrl_samples / pogrl_target_samples"})
    first, second = dashboard["panels"][0]["title"], dashboard["panels"][1]["title"]
    assert unknown_metrics(dashboard, _all_names(exported)) == [
        f"{first}: pogrl_no_such_metric_total", f"{second}: pogrl_samples"]


def test_the_dashboard_shows_every_family_the_api_exports(exported: dict[str, set[str]]) -> None:
    """A metric added to pogrl/services/roles/api/metrics.py needs a panel here
    (deploy/grafana/dashboards/pogrl.json)."""
    used = set().union(*(promql_metric_names(expr) for _, expr in _queries(_dashboard())))
    families = {name for name in exported if not name.endswith("_created")}
    assert sorted(f for f in families if not exported[f] & used) == []


def test_dashboard_structure() -> None:
    dashboard = _dashboard()
    datasource = _provisioning("datasources")["datasources"][0]
    assert dashboard["uid"] == "pogrl"
    ids = [panel["id"] for panel in dashboard["panels"]]
    assert len(ids) == len(set(ids))
    cells: set[tuple[int, int]] = set()
    for panel in dashboard["panels"]:
        grid = panel["gridPos"]
        assert 0 <= grid["x"] < grid["x"] + grid["w"] <= 24, panel["title"]
        mine = {(x, y) for x in range(grid["x"], grid["x"] + grid["w"])
                for y in range(grid["y"], grid["y"] + grid["h"])}
        assert not mine & cells, f"{panel['title']} overlaps another panel"
        cells |= mine
        refs = [target["refId"] for target in panel["targets"]]
        assert refs, panel["title"]
        assert len(refs) == len(set(refs)), panel["title"]
        for source in (panel["datasource"], *(target["datasource"] for target in panel["targets"])):
            assert source == {"type": datasource["type"], "uid": datasource["uid"]}, panel["title"]


def _mounts(service: dict[str, Any]) -> dict[str, str]:
    """A service's bind mounts: container path -> host path (relative to deploy/)."""
    pairs = (volume.split(":") for volume in service["volumes"] if volume.startswith("./"))
    return {container: host for host, container, *_ in pairs}


def test_monitoring_services_are_a_profile_pinned_on_loopback(compose: dict[str, Any]) -> None:
    services = compose["services"]
    assert {name for name, s in services.items() if "profiles" in s} == MONITORING
    for name in MONITORING:
        service = services[name]
        assert service["profiles"] == ["monitoring"], name
        image, _, tag = service["image"].rpartition(":")
        assert image, name
        assert re.fullmatch(r"v?\d+\.\d+\.\d+", tag), f"{name}: pin {service['image']} to a release"
        assert all(port.startswith("127.0.0.1:") for port in service["ports"]), name
        assert not any(str(s).startswith("pogrl_bus") for s in service.get("secrets", [])), name  # no bus secret
    assert services["prometheus"]["secrets"] == ["pogrl_api_token"]
    assert services["prometheus"]["depends_on"] == {"api": {"condition": "service_healthy"}}
    assert services["grafana"]["secrets"] == ["grafana_admin_password"]
    assert services["grafana"]["environment"]["GF_SECURITY_ADMIN_PASSWORD__FILE"] == \
        "/run/secrets/grafana_admin_password"


def test_prometheus_scrapes_the_api_with_its_token(compose: dict[str, Any]) -> None:
    config = yaml.safe_load((DEPLOY / "prometheus" / "prometheus.yml").read_text())
    prometheus = compose["services"]["prometheus"]
    config_path = prometheus["command"][0].removeprefix("--config.file=")
    assert (DEPLOY / _mounts(prometheus)[config_path]).resolve() == DEPLOY / "prometheus" / "prometheus.yml"
    (job,) = config["scrape_configs"]
    api = compose["services"]["api"]["command"]
    assert job["static_configs"] == [{"targets": [f"api:{api[api.index('--api-port') + 1]}"]}]
    assert job["metrics_path"] == "/metrics"
    token_file = job["authorization"]["credentials_file"]
    assert token_file == f"/run/secrets/{prometheus['secrets'][0]}"  # where compose mounts a short-form secret
    assert compose["secrets"]["pogrl_api_token"]["file"] == "./secrets/api_token"


def test_the_api_answers_prometheus_only_with_the_token(tmp_path: Path) -> None:
    """Bound beyond loopback, as in compose, reads need the token: Prometheus sends the file's content, stripped."""
    token_file = tmp_path / "api_token"
    token_file.write_text(TOKEN + "\n")  # as `pogrl secrets init` writes it
    settings = ApiSettings(host="0.0.0.0", timeline_interval_s=0.0)
    assert _scrape(settings).status_code == 401
    response = _scrape(settings, {"Authorization": f"Bearer {token_file.read_text().strip()}"})
    assert response.status_code == 200
    assert "pogrl_samples_total" in response.text


def test_grafana_is_provisioned_with_prometheus_and_the_dashboard(compose: dict[str, Any]) -> None:
    grafana, prometheus = compose["services"]["grafana"], compose["services"]["prometheus"]
    mounts = _mounts(grafana)
    assert mounts["/etc/grafana/provisioning"] == "./grafana/provisioning"
    (datasource,) = _provisioning("datasources")["datasources"]
    assert datasource["type"] == "prometheus"
    published = {port.rsplit(":", 1)[1] for port in prometheus["ports"]}
    assert datasource["url"] in {f"http://prometheus:{port}" for port in published}  # the compose service
    (provider,) = _provisioning("dashboards")["providers"]
    folder = provider["options"]["path"]
    assert (DEPLOY / mounts[folder]).resolve() == DASHBOARD.parent
    home = grafana["environment"]["GF_DASHBOARDS_DEFAULT_HOME_DASHBOARD_PATH"]
    assert home == f"{folder}/{DASHBOARD.name}"
    assert grafana["depends_on"] == {"prometheus": {"condition": "service_healthy"}}
