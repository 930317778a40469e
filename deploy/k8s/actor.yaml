# Stateless actors: scale with `kubectl scale deployment/pogrl-actor --replicas=N`.
# No --index: each pod derives one from its name (docs/deploy.md, "Actor indices").
apiVersion: apps/v1
kind: Deployment
metadata:
  name: pogrl-actor
  labels: {app.kubernetes.io/name: pogrl, app.kubernetes.io/component: actor}
spec:
  replicas: 4
  selector:
    matchLabels: {app.kubernetes.io/name: pogrl, app.kubernetes.io/component: actor}
  template:
    metadata:
      labels: {app.kubernetes.io/name: pogrl, app.kubernetes.io/component: actor}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001}
      containers:
        - name: actor
          image: pogrl:latest
          args: ["actor", "--config", "/config/run.yaml", "--connect", "tcp/pogrl-router:7447"]
          env:
            - {name: OMP_NUM_THREADS, value: "1"}
            - {name: PYTHONUNBUFFERED, value: "1"}
          volumeMounts:
            - {name: config, mountPath: /config, readOnly: true}
            - {name: shm, mountPath: /dev/shm}
          readinessProbe:
            exec: {command: ["pogrl-healthcheck"]}
            periodSeconds: 15
            timeoutSeconds: 20
          livenessProbe:
            exec: {command: ["pogrl-healthcheck"]}
            initialDelaySeconds: 60
            periodSeconds: 30
            timeoutSeconds: 20
          resources:
            requests: {cpu: '1', memory: 1Gi}
      volumes:
        - name: config
          configMap: {name: pogrl-config}
        - name: shm
          emptyDir: {medium: Memory, sizeLimit: 1Gi}
