# lander-server replicas. gRPC on 50051 with TLS (lander-server-tls) and bearer tokens
# (lander-server-tokens): the server refuses a non-loopback listener without both unless told
# --insecure, which this base never says. Metrics stay plaintext HTTP on 9464 (bound to all
# addresses explicitly: the default is loopback) and are annotated for Prometheus.
#
# Zero-loss rolling updates (issue 17; docs/docker.md, "Rolling the servers"): on SIGTERM a
# server drains for up to --grace-period (30 s): health turns NOT_SERVING (readiness fails on
# the next probe), Make is refused with UNAVAILABLE, and every reply tells the clients to move
# their envs to another replica, which they do by rebuilding them there. The server keeps
# listening and serving the vectors it holds meanwhile, so no preStop sleep is needed to
# outlast the endpoint update; it exits as soon as its clients have moved. The pod's grace
# period exceeds the drain timeout so Kubernetes never SIGKILLs a drain that is on time.
# maxUnavailable 0 brings a new pod up (ready) before an old one drains, and the
# PodDisruptionBudget (server-pdb.yaml) lets node drains evict one replica at a time.
#
# Probes: Kubernetes' native `grpc:` probe speaks plaintext only, so both probes exec
# lander-client inside the pod instead; it dials 127.0.0.1 (a SAN of the stack-pki.sh
# certificate) over TLS, verifies the server with ca.pem and asks the gRPC health service, which
# needs no token.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lander-server
  labels:
    app.kubernetes.io/name: lander-server
    app.kubernetes.io/part-of: lunar-lander
spec:
  replicas: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: lander-server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lander-server
        app.kubernetes.io/part-of: lunar-lander
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # Above the server's --grace-period (its drain timeout, 30 s): a drain ends on its own.
      terminationGracePeriodSeconds: 45
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: server
          image: lander-server:latest
          imagePullPolicy: IfNotPresent
          args:
            - --listen=0.0.0.0:50051
            - --metrics=0.0.0.0:9464
            - --tls-cert=/etc/lander/tls/server.pem
            - --tls-key=/etc/lander/tls/server.key
            - --auth-tokens=/etc/lander/tokens/auth-tokens
            # One physics worker per requested core.
            - --workers=2
            # Drain timeout: how long clients get to move their envs after SIGTERM.
            - --grace-period=30
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          readinessProbe:
            exec:
              command: [lander-client, --server=127.0.0.1:50051, --tls-ca=/etc/lander/tls/ca.pem,
                        health]
            periodSeconds: 5
            timeoutSeconds: 3
            # One NOT_SERVING answer (a drain) takes the pod out of the Service.
            failureThreshold: 1
          livenessProbe:
            exec:
              command: [lander-client, --server=127.0.0.1:50051, --tls-ca=/etc/lander/tls/ca.pem,
                        health]
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: [ALL]
          volumeMounts:
            - name: tls
              mountPath: /etc/lander/tls
              readOnly: true
            - name: tokens
              mountPath: /etc/lander/tokens
              readOnly: true
      volumes:
        # Secret volumes are updated in place when the Secret changes; the server re-reads its
        # certificate files without a restart, and the token file on SIGHUP.
        - name: tls
          secret:
            secretName: lander-server-tls
            defaultMode: 0440
        - name: tokens
          secret:
            secretName: lander-server-tokens
            defaultMode: 0440
