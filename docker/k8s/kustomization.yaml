# Kubernetes base of the Lunar Lander service: lander-server replicas behind a headless Service
# (the trainer resolves it to every ready pod and spreads its session streams over them), a
# trainer Job, and the Secrets both need. TLS and bearer tokens are on between them; nothing
# listens in plaintext except the Prometheus metrics endpoints (annotated for scraping).
#
# The Secrets are generated from files this base does not contain (nothing secret is committed;
# pki/ is git-ignored). Make them first, then render or apply:
#
#   docker/pki/stack-pki.sh docker/k8s/pki lander-server   # CA, server cert, tokens
#   kubectl kustomize docker/k8s                            # render (offline)
#   kubectl apply -k docker/k8s                             # or an overlay with namespace/images
#
# Rotation: run stack-pki.sh again and apply; the generated Secret names carry a hash of their
# contents, so the Deployment and the Job roll to the new ones. More in docs/docker.md, "TLS and tokens in the stack and in Kubernetes".
# Plain kustomize v2 fields only: Debian's kubectl 1.20 (kustomize v2.0.3) renders it as well as
# newer ones do.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization

resources:
  - server-deployment.yaml
  - server-pdb.yaml
  - server-service.yaml
  - trainer-job.yaml

generatorOptions:
  labels:
    app.kubernetes.io/part-of: lunar-lander

secretGenerator:
  # The server's certificate and key; ca.pem for its own health probe (lander-client health
  # verifies the server like every other client does).
  - name: lander-server-tls
    files:
      - pki/server.pem
      - pki/server.key
      - pki/ca.pem
  # The --auth-tokens file: token digests and the client ids they stand for.
  - name: lander-server-tokens
    files:
      - pki/auth-tokens
  # What the trainer dials with: the CA and its own token.
  - name: lander-trainer-credentials
    files:
      - pki/ca.pem
      - pki/trainer.token
