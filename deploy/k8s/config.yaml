# The run config every pod mounts at /config/run.yaml: the same file as deploy/run.yaml
# (tests/deploy/test_k8s.py checks they are identical).
apiVersion: v1
kind: ConfigMap
metadata:
  name: pogrl-config
  labels: {app.kubernetes.io/name: pogrl}
data:
  run.yaml: |
    # The run config of deploy/compose.yml and deploy/k8s (mounted at /config/run.yaml in every service).
    # Any RunConfig field may be set here (README.md, pogrl/services/settings.py). Endpoints, the API's
    # bind address and the run directory are given on each service's command line, not here.
    run_id: compose
    task: cartpole
    algo: ppo
    obs: guided
    mask: "1,3"
    steps: 100000
