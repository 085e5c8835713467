# Headless (clusterIP: None): the name lander-server resolves to the address of every ready
# server pod instead of one virtual IP, which is what the trainer's client-side spreading needs
# (kube-proxy would balance per TCP connection and hide the pods). Pods that fail their
# readiness probe drop out of the answer.
apiVersion: v1
kind: Service
metadata:
  name: lander-server
  labels:
    app.kubernetes.io/name: lander-server
    app.kubernetes.io/part-of: lunar-lander
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: lander-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      protocol: TCP
    - name: metrics
      port: 9464
      targetPort: metrics
      protocol: TCP
