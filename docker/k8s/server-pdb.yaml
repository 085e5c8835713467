# Voluntary disruptions (node drains, cluster upgrades) evict at most one lander-server pod at a
# time, so the clients of an evicted pod always have other replicas to move their envs to.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: lander-server
  labels:
    app.kubernetes.io/name: lander-server
    app.kubernetes.io/part-of: lunar-lander
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: lander-server
