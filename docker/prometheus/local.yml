# Prometheus on the loopback for a server and a trainer run by hand with their default metrics
# ports (docs/docker.md, "Watching training"). The job names are the ones the training page
# (consoles/lander.html) and the compose stack's docker/prometheus.yml use.
global:
  scrape_interval: 5s
  scrape_timeout: 4s

scrape_configs:
  - job_name: lander-server
    static_configs:
      - targets: ["127.0.0.1:9464"]
  - job_name: lander-trainer
    static_configs:
      - targets: ["127.0.0.1:9465"]
