# One training run of lander-train against the lander-server replicas. It dials the headless
# Service by DNS and spreads its session streams over every pod the name resolves to; TLS is
# verified with the stack's CA and the calls carry the `lander-trainer` token (read from a file,
# so it appears in neither the pod spec nor `ps`). Its own metrics are plaintext HTTP on 9465.
# The run folder is an emptyDir: mount a PersistentVolumeClaim there (an overlay) to keep the
# checkpoint, CSV files and plot after the pod is gone.
apiVersion: batch/v1
kind: Job
metadata:
  name: lander-trainer
  labels:
    app.kubernetes.io/name: lander-trainer
    app.kubernetes.io/part-of: lunar-lander
spec:
  backoffLimit: 2
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lander-trainer
        app.kubernetes.io/part-of: lunar-lander
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9465"
        prometheus.io/path: /metrics
    spec:
      restartPolicy: Never
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: trainer
          image: lander-trainer:latest
          imagePullPolicy: IfNotPresent
          args:
            - train
            - --server=dns:///lander-server:50051
            - --round-robin
            # At least as many streams as server replicas.
            - --streams=4
            - --envs=16
            - --tls-ca=/etc/lander/credentials/ca.pem
            - --token-file=/etc/lander/credentials/trainer.token
            - --retry-timeout=300
            - --metrics=0.0.0.0:9465
            - --output=/home/lander/runs/k8s
          ports:
            - name: metrics
              containerPort: 9465
              protocol: TCP
          resources:
            requests:
              cpu: "1"
              memory: 512Mi
            limits:
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: [ALL]
          volumeMounts:
            - name: credentials
              mountPath: /etc/lander/credentials
              readOnly: true
            - name: runs
              mountPath: /home/lander/runs
      volumes:
        - name: credentials
          secret:
            secretName: lander-trainer-credentials
            defaultMode: 0440
        - name: runs
          emptyDir: {}
