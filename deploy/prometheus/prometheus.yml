# Prometheus for the compose profile `monitoring` (docs/deploy.md, "Monitoring"): it scrapes the API's
# /metrics, the run's status as the API sees it (pogrl/services/roles/api/metrics.py). Off loopback the API wants
# its bearer token for reads too: the compose secret pogrl_api_token, mounted at /run/secrets/pogrl_api_token.
global:
  scrape_interval: 10s
  scrape_timeout: 5s
  evaluation_interval: 10s

scrape_configs:
  - job_name: pogrl-api
    metrics_path: /metrics
    authorization:
      type: Bearer
      credentials_file: /run/secrets/pogrl_api_token
    static_configs:
      - targets: ["api:8000"]
