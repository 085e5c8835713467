# Prometheus configuration of the compose stack (docker/compose.yaml), baked into the
# lander-prometheus image. Targets are found through Docker's embedded DNS: the service name
# resolves to one address per replica, so `--scale server=3` gives three server targets, each
# labelled with its own instance (address:port).
global:
  scrape_interval: 5s
  scrape_timeout: 4s
  evaluation_interval: 5s

scrape_configs:
  - job_name: lander-server
    dns_sd_configs:
      - names: [server]
        type: A
        port: 9464
        refresh_interval: 5s

  - job_name: lander-trainer
    dns_sd_configs:
      - names: [trainer]
        type: A
        port: 9465
        refresh_interval: 5s

  - job_name: prometheus
    static_configs:
      - targets: ["127.0.0.1:9090"]

  # What batch jobs pushed (lander-train --pushgateway): their final values outlive them.
  # honor_labels keeps the pushed job/instance labels instead of this scrape's own.
  - job_name: pushgateway
    honor_labels: true
    static_configs:
      - targets: ["pushgateway:9091"]
