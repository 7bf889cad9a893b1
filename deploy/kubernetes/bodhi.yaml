# bodhi on Kubernetes: a headless Service and a StatefulSet, one GPU per pod (docs/deploy.md).
# Stable pod names (bodhi-0, bodhi-1, ...) give each pod a session tag nginx routes joins by.
# The image is the .deb (cpack, tests/package_test.sh) installed on a CUDA base image with EGL:
# nothing in this repository builds or publishes it; set `image` to yours.
# Checked by tests/deploy_check.py (a JSON-schema check of the fields below).
apiVersion: v1
kind: Service
metadata:
  name: bodhi
  labels: {app: bodhi}
spec:
  clusterIP: None            # headless: bodhi-0.bodhi, bodhi-1.bodhi, ...
  selector: {app: bodhi}
  ports:
    - {name: http, port: 8080, targetPort: http}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: bodhi
  labels: {app: bodhi}
spec:
  serviceName: bodhi
  replicas: 4
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app: bodhi}
  template:
    metadata:
      labels: {app: bodhi}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/path: /metrics
        prometheus.io/port: "8080"
    spec:
      terminationGracePeriodSeconds: 30   # > --drain-seconds
      containers:
        - name: bodhi
          image: registry.example/bodhi:0.1.0
          command: ["sh", "-c", "exec /usr/bin/bodhi serve --host 0.0.0.0 --port 8080 --gpu 0 --token-file /etc/bodhi/tokens --public-metrics 1 --log-format json --drain-seconds 20 --session-prefix $(echo $POD_NAME | tr - _)"]
          env:
            - name: POD_NAME
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            - {name: NVIDIA_DRIVER_CAPABILITIES, value: "graphics,compute,utility"}  # EGL needs graphics
          resources:
            limits: {nvidia.com/gpu: 1}          # one GPU per pod: --gpu 0 is "its" GPU
          ports:
            - {name: http, containerPort: 8080}
          readinessProbe:
            httpGet: {path: /api/v1/health, port: http}
            periodSeconds: 5
          livenessProbe:
            httpGet: {path: /api/v1/health, port: http}
            periodSeconds: 10
            failureThreshold: 3
          volumeMounts:
            - {name: tokens, mountPath: /etc/bodhi, readOnly: true}
      volumes:
        - name: tokens
          secret: {secretName: bodhi-tokens, defaultMode: 0400}
