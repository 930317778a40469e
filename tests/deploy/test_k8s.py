"""deploy/k8s: every manifest parses, and each workload runs the topology's command with the shared config."""

from __future__ import annotations

from typing import Any

import yaml

from pogrl.services.topology import ENVIRONMENT, SERVICES, Placement, service_args
from tests.deploy.conftest import DEPLOY

K8S = DEPLOY / "k8s"
PLACEMENT = Placement(config="/config/run.yaml", connect="tcp/pogrl-router:7447", listen="tcp/0.0.0.0:7447",
                      run_dir="/runs/latest", api_port=8000, api_host="0.0.0.0",
                      api_token_file="/run/secrets/pogrl/token", restart_in_place=True, scheduler_dir="/state")


def _docs() -> dict[str, list[dict[str, Any]]]:
    return {p.name: [d for d in yaml.safe_load_all(p.read_text()) if d] for p in sorted(K8S.glob("*.yaml"))}


def _by_kind(kind: str) -> dict[str, dict[str, Any]]:
    return {d["metadata"]["name"]: d for docs in _docs().values() for d in docs if d["kind"] == kind}


def test_every_manifest_is_a_well_formed_object() -> None:
    docs = _docs()
    kustomization = docs.pop("kustomization.yaml")[0]
    assert sorted(kustomization["resources"]) == sorted(docs)
    for name, objects in docs.items():
        for obj in objects:
            assert {"apiVersion", "kind", "metadata"} <= set(obj), name
            assert obj["metadata"]["labels"]["app.kubernetes.io/name"] == "pogrl", name


def test_one_deployment_per_role_running_the_topology_command() -> None:
    deployments = _by_kind("Deployment")
    assert set(deployments) == {f"pogrl-{role}" for role in SERVICES}
    for role in SERVICES:
        spec = deployments[f"pogrl-{role}"]["spec"]
        labels = spec["template"]["metadata"]["labels"]
        assert spec["selector"]["matchLabels"] == labels
        assert labels["app.kubernetes.io/component"] == role
        pod = spec["template"]["spec"]
        assert pod["securityContext"]["runAsNonRoot"] is True
        (container,) = pod["containers"]
        assert "command" not in container  # args only: the image's entry point stays
        assert tuple(container["args"]) == service_args(role, PLACEMENT), role
        assert {e["name"]: e["value"] for e in container["env"]} == ENVIRONMENT
        assert {"name": "config", "mountPath": "/config", "readOnly": True} in container["volumeMounts"]
        assert {"name": "config", "configMap": {"name": "pogrl-config"}} in pod["volumes"]
        probe = {"httpGet": {"path": "/healthz", "port": 8000}} if role == "api" else \
            {"exec": {"command": ["pogrl-healthcheck"]}}
        for kind in ("readinessProbe", "livenessProbe"):
            assert probe.items() <= container[kind].items(), (role, kind)
    assert deployments["pogrl-actor"]["spec"]["replicas"] > 1
    assert deployments["pogrl-learner"]["spec"]["replicas"] == 1
    assert deployments["pogrl-learner"]["spec"]["strategy"] == {"type": "Recreate"}
    assert deployments["pogrl-scheduler"]["spec"]["strategy"] == {"type": "Recreate"}
    scheduler_pod = deployments["pogrl-scheduler"]["spec"]["template"]["spec"]
    assert {"name": "state", "mountPath": "/state"} in scheduler_pod["containers"][0]["volumeMounts"]
    claim = {"claimName": "pogrl-scheduler-state"}
    assert {"name": "state", "persistentVolumeClaim": claim} in scheduler_pod["volumes"]


def test_services_volumes_and_config() -> None:
    services = _by_kind("Service")
    assert services["pogrl-router"]["spec"]["ports"][0]["port"] == 7447
    assert services["pogrl-api"]["spec"]["ports"][0]["port"] == 8000
    for name, service in services.items():
        assert service["spec"]["selector"]["app.kubernetes.io/component"] == name.removeprefix("pogrl-")
    assert {"pogrl-runs", "pogrl-scheduler-state"} <= set(_by_kind("PersistentVolumeClaim"))
    config = _by_kind("ConfigMap")["pogrl-config"]
    assert config["data"]["run.yaml"] == (DEPLOY / "run.yaml").read_text()  # the same run config as compose
