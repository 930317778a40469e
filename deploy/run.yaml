# The run config of deploy/compose.yml and deploy/k8s (mounted at /config/run.yaml in every service).
# Any RunConfig field may be set here (README.md, pogrl/services/config/settings.py). Endpoints, the API's
# bind address and the run directory are given on each service's command line, not here.
run_id: compose
task: cartpole
algo: ppo
obs: guided
mask: "1,3"
steps: 100000
# The bus is closed (docs/security.md): TLS, one user per role, and the router's per-role access control.
# The files come from `pogrl secrets init deploy/secrets --run-id compose` and are mounted by compose
# secrets or k8s Secrets at /run/secrets/pogrl-bus/, each service getting only its own.
bus:
  security:
    tls:
      root_ca_certificate: /run/secrets/pogrl-bus/ca.pem
      certificate: /run/secrets/pogrl-bus/router.pem  # the router's; clients need only the CA
      private_key: /run/secrets/pogrl-bus/router.key
    usrpwd:
      credentials_file: /run/secrets/pogrl-bus/credentials  # this service's own `user:password` (actors: all of theirs)
      dictionary_file: /run/secrets/pogrl-bus/users  # the router's: every user of the run
    access_control_file: /run/secrets/pogrl-bus/access_control.json  # the router's
