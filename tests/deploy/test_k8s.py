"""deploy/k8s: every manifest parses, each workload runs the topology's command with the shared config, and
one kustomization line names the image of every pod."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
import yaml

from pogrl.services.runtime.topology import ENVIRONMENT, SERVICES, Placement, service_args
from tests.deploy.conftest import DEPLOY

K8S = DEPLOY / "k8s"
PLACEMENT = Placement(config="/config/run.yaml", connect="tls/pogrl-router:7447", listen="tls/0.0.0.0:7447",
                      run_dir="/runs/latest", api_port=8000, api_host="0.0.0.0",
                      api_token_file="/run/secrets/pogrl/token", router_config=True, restart_in_place=True,
                      scheduler_dir="/state")
WORKLOADS = ("Deployment", "StatefulSet")
BUS_SECRET = {"router": "pogrl-bus-router", "scheduler": "pogrl-bus-scheduler", "learner": "pogrl-bus-learner",
              "api": "pogrl-bus-api", "actor": "pogrl-bus-actors"}


def _docs() -> dict[str, list[dict[str, Any]]]:
    return {p.name: [d for d in yaml.safe_load_all(p.read_text()) if d] for p in sorted(K8S.glob("*.yaml"))}


def _by_kind(*kinds: str) -> dict[str, dict[str, Any]]:
    return {d["metadata"]["name"]: d for docs in _docs().values() for d in docs if d["kind"] in kinds}


def test_every_manifest_is_a_well_formed_object() -> None:
    docs = _docs()
    kustomization = docs.pop("kustomization.yaml")[0]
    assert sorted(kustomization["resources"]) == sorted(docs)
    for name, objects in docs.items():
        for obj in objects:
            assert {"apiVersion", "kind", "metadata"} <= set(obj), name
            assert obj["metadata"]["labels"]["app.kubernetes.io/name"] == "pogrl", name


def test_one_workload_per_role_running_the_topology_command() -> None:
    deployments = _by_kind(*WORKLOADS)
    assert set(deployments) == {f"pogrl-{role}" for role in SERVICES}
    assert deployments["pogrl-actor"]["kind"] == "StatefulSet"  # pod pogrl-actor-K is actor-K, a known bus user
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
        assert {e["name"]: e["value"] for e in container["env"] if "value" in e} == ENVIRONMENT
        assert {"name": "config", "mountPath": "/config", "readOnly": True} in container["volumeMounts"]
        assert {"name": "config", "configMap": {"name": "pogrl-config"}} in pod["volumes"]
        exec_probe = {"exec": {"command": ["pogrl-healthcheck"]}}
        probes = {"readinessProbe": {"httpGet": {"path": "/readyz", "port": 8000}},
                  "livenessProbe": {"httpGet": {"path": "/healthz", "port": 8000}}} if role == "api" else \
            {"readinessProbe": exec_probe, "livenessProbe": exec_probe}
        for kind, probe in probes.items():
            assert probe.items() <= container[kind].items(), (role, kind)
    assert deployments["pogrl-actor"]["spec"]["replicas"] > 1
    index = {e["name"]: e for e in deployments["pogrl-actor"]["spec"]["template"]["spec"]["containers"][0]["env"]}
    assert index["POGRL_ACTOR_INDEX"]["valueFrom"] == {
        "fieldRef": {"fieldPath": "metadata.labels['apps.kubernetes.io/pod-index']"}}
    assert deployments["pogrl-learner"]["spec"]["replicas"] == 1
    assert deployments["pogrl-learner"]["spec"]["strategy"] == {"type": "Recreate"}
    assert deployments["pogrl-scheduler"]["spec"]["strategy"] == {"type": "Recreate"}
    scheduler_pod = deployments["pogrl-scheduler"]["spec"]["template"]["spec"]
    assert {"name": "state", "mountPath": "/state"} in scheduler_pod["containers"][0]["volumeMounts"]
    claim = {"claimName": "pogrl-scheduler-state"}
    assert {"name": "state", "persistentVolumeClaim": claim} in scheduler_pod["volumes"]


def test_each_pod_mounts_only_its_roles_bus_secret() -> None:
    """At /run/secrets/pogrl-bus, where deploy/run.yaml (the ConfigMap) looks; readable by the pods' group."""
    for name, workload in _by_kind(*WORKLOADS).items():
        role = name.removeprefix("pogrl-")
        pod = workload["spec"]["template"]["spec"]
        (container,) = pod["containers"]
        assert {"name": "bus", "mountPath": "/run/secrets/pogrl-bus", "readOnly": True} in container["volumeMounts"]
        assert {"name": "bus", "secret": {"secretName": BUS_SECRET[role], "defaultMode": 0o440}} in pod["volumes"]
        assert pod["securityContext"]["fsGroup"] == 10001, role


def test_create_secrets_makes_each_role_its_own(tmp_path: Path) -> None:
    """deploy/k8s/create-secrets.sh with a stand-in kubectl: which files go into which Secret."""
    fake = tmp_path / "bin"
    fake.mkdir()
    log = tmp_path / "kubectl.log"
    (fake / "kubectl").write_text(f'#!/bin/sh\ncase "$*" in *create*) echo "$*" >> {log} ;; esac\n')
    (fake / "kubectl").chmod(0o755)
    subprocess.run(["sh", str(K8S / "create-secrets.sh"), "S", "-n", "pogrl"], check=True,
                   env={"PATH": f"{fake}:/usr/bin:/bin"})
    lines = [line.split() for line in log.read_text().splitlines()]
    made = {words[words.index("generic") + 1]: sorted(w.split("=", 1)[1] for w in words if w.startswith("--from"))
            for words in lines}
    assert all(words[:2] == ["-n", "pogrl"] for words in lines)  # kubectl options pass through
    assert made == {
        "pogrl-bus-router": sorted(["ca.pem=S/ca.pem", "router.pem=S/router.pem", "router.key=S/router.key",
                                    "users=S/users", "access_control.json=S/access_control.json",
                                    "credentials=S/credentials/control"]),
        **{f"pogrl-bus-{r}": sorted(["ca.pem=S/ca.pem", f"credentials=S/credentials/{r}"])
           for r in ("scheduler", "learner", "api")},
        "pogrl-bus-actors": sorted(["ca.pem=S/ca.pem", "credentials=S/actors"]),
        "pogrl-api-token": ["token=S/api_token"],
    }


def test_services_volumes_and_config() -> None:
    services = _by_kind("Service")
    assert services["pogrl-router"]["spec"]["ports"][0]["port"] == 7447
    assert services["pogrl-api"]["spec"]["ports"][0]["port"] == 8000
    for name, service in services.items():
        assert service["spec"]["selector"]["app.kubernetes.io/component"] == name.removeprefix("pogrl-")
    assert {"pogrl-runs", "pogrl-scheduler-state"} <= set(_by_kind("PersistentVolumeClaim"))
    config = _by_kind("ConfigMap")["pogrl-config"]
    assert config["data"]["run.yaml"] == (DEPLOY / "run.yaml").read_text()  # the same run config as compose


def _images(rendered: str) -> list[str]:
    return [c["image"] for d in yaml.safe_load_all(rendered) if d and d["kind"] in WORKLOADS
            for c in d["spec"]["template"]["spec"]["containers"]]


def test_the_api_probe_paths_tell_ready_from_alive() -> None:
    """Before its bus subscriptions are in place the API is alive (/healthz 200) but not ready (/readyz 503)."""
    from fastapi.testclient import TestClient

    from pogrl.services.config.settings import build_config
    from pogrl.services.roles.api.app import build_context, create_app

    context = build_context(build_config({}), lambda key, payload: None)
    subscribed = False
    context.ready = lambda: subscribed
    client = TestClient(create_app(context))
    assert (client.get("/healthz").status_code, client.get("/readyz").status_code) == (200, 503)
    subscribed = True
    assert (client.get("/healthz").status_code, client.get("/readyz").status_code) == (200, 200)


def test_one_kustomization_entry_names_every_pods_image() -> None:
    (image,) = _docs()["kustomization.yaml"][0]["images"]
    assert set(image) == {"name", "newName", "newTag"}
    for name, workload in _by_kind(*WORKLOADS).items():
        (container,) = workload["spec"]["template"]["spec"]["containers"]
        assert container["image"].split(":")[0] == image["name"], name  # so the images transformer rewrites it
        assert container["imagePullPolicy"] == "IfNotPresent", name  # a kind/minikube-loaded image is used as is


@pytest.mark.skipif(shutil.which("kubectl") is None, reason="no kubectl (its built-in kustomize renders deploy/k8s)")
def test_kustomize_sets_the_registry_of_every_pod(tmp_path: Path) -> None:
    """`kubectl kustomize` renders the default image, and after the edit `kustomize edit set image` makes (one
    entry of images:), the registry's image in every pod."""
    def render(directory: Path) -> list[str]:
        result = subprocess.run(["kubectl", "kustomize", str(directory)], capture_output=True, text=True,
                                check=False, timeout=60)
        assert result.returncode == 0, result.stderr
        return _images(result.stdout)

    (image,) = _docs()["kustomization.yaml"][0]["images"]
    assert set(render(K8S)) == {f"{image['newName']}:{image['newTag']}"}
    copy = tmp_path / "k8s"
    shutil.copytree(K8S, copy)
    kustomization = yaml.safe_load((copy / "kustomization.yaml").read_text())
    kustomization["images"] = [{"name": "pogrl", "newName": "registry.example.org/team/pogrl", "newTag": "0.1.0"}]
    (copy / "kustomization.yaml").write_text(yaml.safe_dump(kustomization))
    images = render(copy)
    assert len(images) == len(SERVICES)
    assert set(images) == {"registry.example.org/team/pogrl:0.1.0"}


def test_docs_say_how_the_image_reaches_the_cluster() -> None:
    text = (DEPLOY.parent / "docs" / "deploy.md").read_text()
    for step in ("docker build -f deploy/Dockerfile", "kind load docker-image", "minikube image load",
                 "docker push", "kustomize edit set image", "kubectl apply -k deploy/k8s"):
        assert step in text, step
