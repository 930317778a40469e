# A run config with a secured bus: TLS only, user/password authentication, and access control that
# lets only the run's user publish or subscribe under pogrl/secure/**. Paths are where
# docs/deploy.md ("Securing the bus") mounts the files; make the certificates with gen-certs.sh.
run_id: secure
task: cartpole
algo: ppo
obs: guided
mask: "1,3"
steps: 100000
bus:
  security:
    tls:
      root_ca_certificate: /config/zenoh/certs/ca.pem
      certificate: /config/zenoh/certs/router.pem  # used by listeners (the router) only, unless mtls
      private_key: /config/zenoh/certs/router.key
      mtls: false
      verify_name_on_connect: true
      required: true  # tcp/ endpoints are refused before a session opens
    usrpwd:
      user: pogrl  # $POGRL_BUS_USER overrides it per service
      password_file: /run/secrets/pogrl_bus_password  # or $POGRL_BUS_PASSWORD
      dictionary_file: /run/secrets/pogrl_bus_users  # the router's accepted users (users.txt.example)
    access_control:  # applied by the router; the same as run_access_control("secure", ["pogrl"])
      enabled: true
      default_permission: deny
      rules:
        - id: run
          messages: [put, delete, declare_subscriber, query, reply, declare_queryable,
                     liveliness_token, liveliness_query, declare_liveliness_subscriber]
          flows: [ingress, egress]
          permission: allow
          key_exprs: ["pogrl/secure/**"]
      subjects:
        - id: run-members
          usernames: [pogrl]
      policies:
        - id: run-members-may-use-the-run
          rules: [run]
          subjects: [run-members]
